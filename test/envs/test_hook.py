"""CraneWind-v0 with a hook block (core/hook.py): the observed swing is the rope's, tip to hook block."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.core.rotation import quat_to_matrix
from crane_wind_sim.core.snapshot import records
from crane_wind_sim.design.envs import CraneWindEnv, CraneWindVectorEnv

HOOKED = ['hook.mass:=40.0', 'sling.length:=2.0', 'initial.rope_angles:=[0.05, -0.03]']


def _angles(d: np.ndarray) -> tuple[float, float]:
    """Return (theta_x, theta_y) of a rope vector, as initial.rope_angles (core/swing.py)."""
    u = d / np.linalg.norm(d)
    return math.asin(u[1]), math.atan2(-u[0], -u[2])


def test_an_episode_with_a_hook_block_observes_the_ropes_swing() -> None:
    """A slewing episode with hook.mass > 0 runs; at every step the swing is the snapshot's hook minus tip.

    The rates are those of the record's hook velocity (the state's), checked against the angles'
    central differences (to 2 % of their peak: the steps resolve the fast mode coarsely). The
    load's own line (tip to its hook point) swings differently, so the observation is not it; the
    core fed the same inputs ends in the same state exactly.
    """
    env = CraneWindEnv(overrides=HOOKED, wind='constant:speed=8', episode_s=3.0, ticks_per_step=2)
    assert env.params.hook.enabled
    obs, _ = env.reset(seed=1)
    rows, angles, loads = [obs], [], []
    action = np.array([0.1])
    for k in range(env.steps_per_episode + 1):
        if k:
            obs, reward, terminated, truncated, _ = env.step(action)
            rows.append(obs)
            assert math.isfinite(reward) and not terminated
        snap = env.simulation.snapshot()
        angles.append(_angles(np.subtract(snap.hook, snap.boom_tip)))
        rec = records(env.simulation.snapshot_row())
        np.testing.assert_allclose(rec['hook_position'], snap.hook, rtol=0.0, atol=1e-12)  # rope ends at the hook
        r = np.array(quat_to_matrix(tuple(rec['orientation'].tolist())))
        point = np.array(snap.position) + r @ np.array(env.params.load.hook_offset)
        loads.append(_angles(point - np.array(snap.boom_tip)))
    assert truncated
    obs_all = np.array(rows)
    np.testing.assert_allclose(obs_all[:, 0:2], np.array(angles), rtol=0.0, atol=1e-12)
    assert np.max(np.abs(obs_all[:, 0:2] - np.array(loads))) > 1e-3  # the sling swings on its own
    dt = env.step_s
    rates = (obs_all[2:, 0:2] - obs_all[:-2, 0:2]) / (2.0 * dt)
    np.testing.assert_allclose(obs_all[1:-1, 2:4], rates, rtol=0.0, atol=0.02 * np.max(np.abs(rates)))

    sim = Simulation(env.params)
    winds = env.wind_schedule(env.episode_wind)
    for k in range(env.steps_per_episode * env.ticks_per_step):
        sim.set_wind(tuple(winds[k].tolist()))
        sim.command_velocity('slew', 0.1)
        sim.advance()
    np.testing.assert_array_equal(sim.state, env.simulation.state)
    np.testing.assert_array_equal(sim.hook_state, env.simulation.hook_state)


def test_at_reset_the_swing_is_the_initial_rope_angles() -> None:
    """At reset the observation's swing is initial.rope_angles, at rest."""
    obs, _ = CraneWindEnv(overrides=HOOKED).reset()
    np.testing.assert_allclose(obs[0:4], (0.05, -0.03, 0.0, 0.0), rtol=0.0, atol=1e-12)


def test_the_vector_env_refuses_a_hook_block() -> None:
    """The vector env's batch carries no hook block: a clear ParameterError naming hook.mass."""
    with pytest.raises(ParameterError, match=r'hook\.mass.*CraneWindEnv'):
        CraneWindVectorEnv(2, overrides=HOOKED)
