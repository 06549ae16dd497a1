"""Tests of the Gymnasium environment CraneWind-v0: the checker, seeding, and the offline simulator's trajectory."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import crane_wind_sim
from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import BagWriter, read_messages
from crane_wind_sim.control.cycle import cycle_velocities
from crane_wind_sim.core import ParameterError
from crane_wind_sim.design.envs import OBSERVATION_NAMES, CraneWindEnv, SlewToTarget
from crane_wind_sim.messages.interface import INPUTS, resolve
from crane_wind_sim.scenarios.builtin import SCENARIOS, crane_cycle_commands

CRANE = str(SCENARIOS['paper-crane-cycle'].param_path())


def test_registered_and_passes_the_env_checker() -> None:
    """gymnasium.make builds the env from its id and gymnasium's own checker finds nothing wrong."""
    env = gym.make(crane_wind_sim.ENV_ID, param_files=[CRANE], wind='kaimal:mean=12,seed=3')
    assert isinstance(env.unwrapped, CraneWindEnv)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        check_env(env.unwrapped, skip_render_check=True)
    # Only the unbounded observation space (rates and wind have no natural bound) is remarked on.
    assert all('infinity' in str(w.message) for w in caught), [str(w.message) for w in caught]
    assert env.observation_space.shape == (len(OBSERVATION_NAMES),)
    assert env.action_space.high.tolist() == [0.3]  # the slew's speed limit in the default parameters


def test_make_imports_the_package_itself() -> None:
    """gymnasium.make('crane_wind_sim:crane_wind_sim/CraneWind-v0') works in a process that has not imported it."""
    import subprocess
    import sys

    code = ("import sys, gymnasium as gym; assert 'crane_wind_sim' not in sys.modules; "
            "env = gym.make('crane_wind_sim:crane_wind_sim/CraneWind-v0'); print(type(env.unwrapped).__name__)")
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, timeout=120, check=True)
    assert done.stdout.strip() == 'CraneWindEnv'


def test_reset_with_a_seed_repeats_the_episode() -> None:
    """reset(seed=s) gives the same turbulence and trajectory again; another seed another turbulence."""
    env = CraneWindEnv(param_files=[CRANE], wind='kaimal:mean=12,seed=3')

    def episode(seed: int) -> np.ndarray:
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(40):
            out.append(env.step(np.array([0.2]))[0])
        return np.array(out)

    a, b, c = episode(7), episode(7), episode(8)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a[:, 12] - c[:, 12])) > 0.1  # the wind at the load differs


def test_fixed_turbulence_keeps_the_specs_seed() -> None:
    """random_turbulence=False uses the spec's own seed whatever the reset seed."""
    env = CraneWindEnv(param_files=[CRANE], wind='kaimal:mean=12,seed=3', random_turbulence=False)
    w1 = env.reset(seed=1)[0][12:]
    w2 = env.reset(seed=2)[0][12:]
    np.testing.assert_array_equal(w1, w2)
    assert env.episode_wind.source.seed == 3


def test_env_and_offline_simulate_give_the_same_trajectory(tmp_path: Path) -> None:
    """The paper's cycle under an EOG through the env and through `crane-wind-sim simulate` agree to 1e-9 m."""
    duration = 12.0  # the slew and the start of the telescope
    spec = 'eog:mean=8,gust=6,start=2'
    bag = tmp_path / 'commands'
    with BagWriter(bag) as writer:
        topic = resolve(INPUTS['joint_commands'].name)
        writer.add_topic(topic, INPUTS['joint_commands'].msgtype)
        for m in crane_cycle_commands(duration):
            writer.write(topic, m.time_ns, m.msg)
    out = tmp_path / 'sim'
    assert main(['simulate', '--params', CRANE, '--inputs', str(bag), '--wind', spec,
                 '--duration', str(duration), '--out', str(out), '--quiet']) == 0
    poses = {m.time_ns: m.msg.pose.position for m in read_messages(out, topics={'/load/pose': 'geometry_msgs/msg/PoseStamped'})}

    env = CraneWindEnv(param_files=[CRANE], joints=('slew', 'telescope', 'luff', 'winch'), wind=spec,
                       episode_s=duration, ticks_per_step=5)
    env.reset(seed=0)
    errors = []
    truncated = False
    while not truncated:
        t = env.simulation.time_ns * 1e-9
        _, _, _, truncated, info = env.step(np.array(cycle_velocities(t)))
        p = poses[info['time_ns']]
        errors.append(math.dist(info['load_position'], (p.x, p.y, p.z)))
    snap = env.simulation.snapshot()
    assert len(errors) == round(duration / 0.05)
    assert max(errors) <= 1e-9
    # The run moved: the slew swung the load by metres, so agreement is not trivial.
    start = poses[min(poses)]
    assert math.dist((start.x, start.y, start.z), snap.position) > 5.0


def test_info_has_the_sim_time_and_the_load_position() -> None:
    """info holds the sim time (s, and ns exactly) and the load's centre of mass: those of the snapshot."""
    env = CraneWindEnv(param_files=[CRANE], wind='constant:speed=9', ticks_per_step=3, episode_s=0.5)
    _, info = env.reset(seed=0)
    infos = [info]
    truncated = False
    while not truncated:
        _, _, _, truncated, info = env.step(env.action_space.high)
        infos.append(info)
        snap = env.simulation.snapshot()
        assert info['time_ns'] == snap.time_ns and info['time_s'] == snap.time_ns * 1e-9
        assert tuple(info['load_position']) == snap.position
    assert [i['time_ns'] for i in infos] == [k * 3 * env.dt_ns for k in range(len(infos))]
    assert infos[0]['time_s'] == 0.0 and math.dist(infos[0]['load_position'], infos[-1]['load_position']) > 1e-3
    info['load_position'][:] = 0.0  # a copy: the caller's to keep or change
    assert env.simulation.snapshot().position == snap.position


def test_default_reward_is_the_documented_cost() -> None:
    """SlewToTarget is minus dt times the weighted squares of slew error, swing, swing rate and action."""
    reward = SlewToTarget(target=1.0, slew_weight=2.0, swing_weight=3.0, rate_weight=5.0, action_weight=7.0)
    obs = np.zeros(len(OBSERVATION_NAMES))
    obs[OBSERVATION_NAMES.index('slew_position')] = 1.5
    obs[0:4] = [0.1, -0.2, 0.3, 0.4]
    expected = -0.05 * (2.0 * 0.25 + 3.0 * 0.05 + 5.0 * 0.25 + 7.0 * 0.04)
    assert reward(obs, np.array([0.2]), 0.05) == pytest.approx(expected, rel=1e-12)
    batch = reward(np.stack([obs, obs]), np.array([[0.2], [0.2]]), 0.05)
    np.testing.assert_allclose(batch, [expected, expected], rtol=1e-12)


def test_a_single_parameter_file_and_a_bad_weight() -> None:
    """param_files may be one path; a negative reward weight is refused naming it."""
    env = CraneWindEnv(param_files=str(SCENARIOS['paper-wind-tunnel'].param_path()), overrides='rope.length:=0.28')
    assert env.params.load.mass == 0.133
    with pytest.raises(ParameterError, match='swing_weight'):
        SlewToTarget(target=0.0, swing_weight=-1.0)


def test_a_swapped_reward_is_used() -> None:
    """A reward callable given to the env is what step returns."""
    env = CraneWindEnv(param_files=[CRANE], reward=lambda obs, act, dt: obs[8] * dt)
    env.reset(seed=0)
    obs, reward, *_ = env.step(np.array([0.3]))
    assert reward == pytest.approx(obs[8] * env.step_s) and obs[8] > 0.0


@pytest.mark.parametrize(('kwargs', 'match'), [
    ({'joints': ('boom',)}, 'boom'),
    ({'joints': ('slew', 'slew')}, 'distinct'),
    ({'ticks_per_step': 0}, 'ticks_per_step'),
    ({'episode_s': -1.0}, 'episode_s'),
    ({'wind': 'gale:speed=3'}, 'unknown kind'),
    ({'overrides': ['load.mass:=-1.0']}, 'load.mass'),
])
def test_bad_settings_are_refused(kwargs: dict, match: str) -> None:
    """A bad joint, step, episode, wind spec or parameter is a ParameterError naming it."""
    with pytest.raises(ParameterError, match=match):
        CraneWindEnv(**kwargs)


def test_recorded_wind_reaches_the_load(tmp_path: Path) -> None:
    """A recorded series (file: spec) is the wind at the load, held from each message's tick (20 Hz, linear between samples)."""
    record = tmp_path / 'wind.csv'
    record.write_text('time,speed\n0.0,2.0\n1.0,6.0\n', encoding='utf-8')
    env = CraneWindEnv(param_files=[CRANE], wind=f'file:path={record},towards=1.5707963267948966', episode_s=2.0)
    obs, _ = env.reset(seed=0)
    assert obs[12:15] == pytest.approx((0.0, 2.0, 0.0), abs=1e-12)
    for _ in range(10):  # 0.5 s
        obs, *_ = env.step(np.array([0.0]))
    # The message at 0.5 s (4.0 m/s, towards +y) is in force over the next tick.
    assert obs[12:15] == pytest.approx((0.0, 4.0, 0.0), abs=1e-9)
