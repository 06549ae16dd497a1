"""CraneWind-v0 on a moving base (core/base.py): a base acceleration and the sea state; the vector env refuses them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim.core import BaseParams, ParameterError, Simulation
from crane_wind_sim.design.envs import CraneWindEnv, CraneWindVectorEnv

from ..core.support import G, params


def _episode(env: CraneWindEnv, steps: int | None = None) -> tuple[np.ndarray, list[np.ndarray]]:
    """Return the observations of an episode of zero actions (reset(seed=3)) and the load's positions."""
    obs, info = env.reset(seed=3)
    rows, positions = [obs], [info['load_position']]
    for _ in range(env.steps_per_episode if steps is None else steps):
        obs, _, _, _, info = env.step(np.zeros(env.action_space.shape))
        rows.append(obs)
        positions.append(info['load_position'])
    return np.array(rows), positions


def test_constant_base_acceleration_holds_the_swing() -> None:
    """A base accelerating at a holds the load at atan(a/g) behind the moved tip: the observed swing stays there.

    As test/core/test_base.py: the load starts at that angle with the base at rest, its relative
    equilibrium. The observation is the rope's from the moved tip: from the fixed one it would
    be off by the base's 30 m of travel. A function of time giving a, and the core fed a at every
    tick, give the same episode exactly.
    """
    a, mass, seconds = 1.5, 10.0, 20.0
    theta = math.atan(a / G)
    p = params(mass=mass, rope_angles=(0.0, theta))
    env = CraneWindEnv(params=p, base_acceleration=(a, 0.0, 0.0), episode_s=seconds)
    obs, positions = _episode(env)
    np.testing.assert_allclose(obs[:, 1], theta, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(obs[:, [0, 2, 3]], 0.0, rtol=0.0, atol=1e-8)
    snap = env.simulation.snapshot()
    assert snap.tension == pytest.approx(mass * math.hypot(G, a), rel=1e-9)
    assert positions[-1][0] - positions[0][0] == pytest.approx(0.5 * a * seconds**2, rel=1e-6)  # 300 m

    timed = CraneWindEnv(params=p, base_acceleration=lambda t: (a, 0.0, 0.0), episode_s=seconds)
    np.testing.assert_array_equal(_episode(timed)[0], obs)
    sim = Simulation(p)
    for _ in range(env.steps_per_episode * env.ticks_per_step):
        sim.set_base_acceleration((a, 0.0, 0.0))
        sim.advance()
    np.testing.assert_array_equal(sim.state, env.simulation.state)


def test_a_base_acceleration_of_time_is_taken_at_each_tick() -> None:
    """base_acceleration(t) is called with the sim time at each tick's start; the env equals the core fed so."""
    p = params(mass=10.0)

    def accel(t: float) -> tuple[float, float, float]:
        return (0.8 * math.sin(1.3 * t), -0.4 * math.cos(0.7 * t), 0.1)

    env = CraneWindEnv(params=p, base_acceleration=accel, episode_s=2.0)
    obs, _ = _episode(env)
    sim = Simulation(p)
    for _ in range(env.steps_per_episode * env.ticks_per_step):
        sim.set_base_acceleration(accel(sim.time_ns * 1e-9))
        sim.advance()
    np.testing.assert_array_equal(sim.state, env.simulation.state)
    assert np.max(np.abs(obs[:, 0:2])) > 1e-3  # the varying acceleration swung the load


def test_sea_state_through_the_overrides() -> None:
    """A sea state and a tilt set by -p overrides: the observed swing is the rope's, hook minus the moved tip."""
    env = CraneWindEnv(overrides=['base.heave.amplitude:=0.5', 'base.heave.period:=6.0',
                                  'base.roll.amplitude:=0.05', 'base.roll.period:=8.0', 'base.tilt:=[0.0, 0.02]'],
                       episode_s=3.0)
    assert env.params.base == BaseParams(heave_amplitude=0.5, heave_period=6.0, roll_amplitude=0.05, roll_period=8.0,
                                         tilt=(0.0, 0.02))
    obs, info = env.reset()
    tips = []
    for k in range(env.steps_per_episode + 1):
        if k:
            obs, _, _, _, info = env.step(np.zeros(env.action_space.shape))
        snap = env.simulation.snapshot()
        tips.append(snap.boom_tip)
        u = np.subtract(snap.hook, snap.boom_tip)
        u /= np.linalg.norm(u)
        np.testing.assert_allclose(obs[0:2], (math.asin(u[1]), math.atan2(-u[0], -u[2])), rtol=0.0, atol=1e-12)
    assert np.ptp(np.array(tips)[:, 2]) > 0.3  # the base heaved and rolled the tip
    assert np.max(np.abs(obs[0:2])) > 1e-3


def test_no_or_a_zero_base_acceleration_changes_nothing() -> None:
    """The default env, a zero constant and a function giving zeros: the same episode, byte for byte."""
    default = _episode(CraneWindEnv(episode_s=2.0))[0]
    for base in ((0.0, 0.0, 0.0), lambda t: (0.0, 0.0, 0.0)):
        np.testing.assert_array_equal(_episode(CraneWindEnv(episode_s=2.0, base_acceleration=base))[0], default)
    assert CraneWindEnv(base_acceleration=[0, 0, 0]).base_acceleration is None


@pytest.mark.parametrize(('base', 'match'), [
    ((math.nan, 0.0, 0.0), 'not finite'),
    ((0.0, 0.0, 200.0), 'absurd'),
    ((1.0, 2.0), '3 numbers'),
    ('fast', 'base_acceleration'),
])
def test_bad_base_acceleration_refused(base: object, match: str) -> None:
    """A constant that is not three finite numbers under 100 m/s^2 is refused, naming it."""
    with pytest.raises(ParameterError, match=match):
        CraneWindEnv(base_acceleration=base)  # type: ignore[arg-type]


@pytest.mark.parametrize('kwargs', [
    {'base_acceleration': (0.5, 0.0, 0.0)},
    {'overrides': ['base.heave.amplitude:=0.5', 'base.heave.period:=6.0']},
    {'overrides': ['base.tilt:=[0.02, 0.0]']},
])
def test_vector_env_refuses_a_moving_base(kwargs: dict) -> None:
    """The batch has no moving base: a base acceleration, a sea state or a tilt is refused, saying so."""
    with pytest.raises(ParameterError, match='does not support a moving base'):
        CraneWindVectorEnv(2, **kwargs)
