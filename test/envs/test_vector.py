"""Tests of the vectorised CraneWind-v0: the batch agrees with the single environments."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import crane_wind_sim
from crane_wind_sim.design.envs import CraneWindEnv, CraneWindVectorEnv
from crane_wind_sim.scenarios.builtin import SCENARIOS

CRANE = str(SCENARIOS['paper-crane-cycle'].param_path())


def test_make_vec_uses_the_batch() -> None:
    """gymnasium.make_vec builds the batched vector env from the registered vector entry point."""
    venv = gym.make_vec(crane_wind_sim.ENV_ID, num_envs=3, param_files=[CRANE])
    assert isinstance(venv, CraneWindVectorEnv)
    assert venv.observation_space.shape == (3, 15) and venv.action_space.shape == (3, 1)


def test_batch_matches_single_envs_and_autoresets() -> None:
    """Sub-env i equals CraneWindEnv reset with seed + i, step for step, and resets the step after truncation."""
    kwargs = {'param_files': [CRANE], 'joints': ('slew', 'luff'), 'wind': 'kaimal:mean=10,seed=1',
              'episode_s': 1.0}
    n = 3
    venv = CraneWindVectorEnv(n, **kwargs)
    singles = [CraneWindEnv(**kwargs) for _ in range(n)]
    rng = np.random.default_rng(5)
    obs, infos = venv.reset(seed=10)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=10 + i)
        np.testing.assert_array_equal(obs[i], o)
        assert infos['time_ns'][i] == info['time_ns'] == 0 and infos['time_s'][i] == info['time_s']
        np.testing.assert_array_equal(infos['load_position'][i], info['load_position'])
    steps = round(1.0 / 0.05)
    swing = 0.0
    for k in range(steps + 1):
        actions = rng.uniform(venv.action_space.low, venv.action_space.high)
        obs, rewards, terminated, truncated, infos = venv.step(actions)
        assert infos['load_position'].shape == (n, 3) and infos['time_ns'].dtype == np.int64
        if k < steps:
            swing = max(swing, float(np.max(np.abs(obs[:, 0:2]))))
            for i, env in enumerate(singles):
                o, r, te, tr, info = env.step(actions[i])
                np.testing.assert_allclose(obs[i], o, rtol=0.0, atol=1e-12)
                assert infos['time_ns'][i] == info['time_ns'] and infos['time_s'][i] == info['time_s']
                np.testing.assert_allclose(infos['load_position'][i], info['load_position'], rtol=0.0, atol=1e-12)
                assert abs(rewards[i] - r) <= 1e-12
                assert (terminated[i], truncated[i]) == (te, tr)
        else:  # the step after truncation: every sub-env starts again
            assert not truncated.any() and np.all(rewards == 0.0) and np.all(infos['time_ns'] == 0)
            for i, env in enumerate(singles):
                np.testing.assert_array_equal(obs[i][4:12], env.reset()[0][4:12])
    # The agreement is not trivial: the wind and the random slew and luff commands swung the loads.
    assert swing > 1e-3
