"""Tests of Batch: many sims in one compiled call per tick, equal to Simulations fed the same inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim import config
from crane_wind_sim.core import InputError, Simulation
from crane_wind_sim.core.batch import Batch
from crane_wind_sim.scenarios.builtin import SCENARIOS
from crane_wind_sim.sweep.metrics import rope_angles


def _params(*overrides: str):
    return config.to_sim_params(config.resolve([SCENARIOS['paper-crane-cycle'].param_path()], list(overrides)))


def test_batch_equals_simulations_bit_for_bit() -> None:
    """Three sims with their own commands and winds end where three Simulations do, exactly."""
    p = _params('wind.profile:=power_law')
    joints = ('slew', 'luff', 'winch')
    batch = Batch(p, 3, joints=joints)
    sims = [Simulation(p) for _ in range(3)]
    rng = np.random.default_rng(2)
    for _ in range(150):
        commands = rng.uniform(-0.4, 0.4, size=(3, 3))  # beyond the limits too: both clamp
        wind = rng.uniform(-12.0, 12.0, size=(3, 3))
        batch.advance(commands, wind)
        for i, sim in enumerate(sims):
            sim.set_wind(tuple(wind[i]))
            for j, v in zip(joints, commands[i]):
                sim.command_velocity(j, v)
            sim.advance()
    for i, sim in enumerate(sims):
        np.testing.assert_array_equal(batch.y[i], sim.state)
        np.testing.assert_array_equal(batch.q[i], sim.joints[0])
        np.testing.assert_array_equal(batch.qd[i], sim.joints[1])
        assert batch.time_ns[i] == sim.time_ns
    assert np.ptp(batch.q[:, 0]) > 0.01  # the sims went their own ways


def test_observations_match_the_snapshot() -> None:
    """observe() gives the snapshot's rope angles, joints and wind at the load; its rates the angles' derivative."""
    p = _params('wind.profile:=power_law', 'initial.rope_angles:=[0.05, -0.03]')
    batch = Batch(p, 1)
    sim = Simulation(p)
    wind = np.array([[8.0, 3.0, 0.0]])
    history = []
    for _ in range(60):
        batch.advance([[0.0, 0.0, 0.0, 0.0]], wind)
        sim.set_wind(tuple(wind[0]))
        for j in range(4):
            sim.command_velocity(j, 0.0)
        snap = sim.step()
        obs = batch.observe()[0]
        _, tx, ty = rope_angles(np.subtract(snap.hook, snap.boom_tip)[None])
        assert obs[0:2] == pytest.approx((tx[0], ty[0]), abs=1e-12)
        np.testing.assert_array_equal(obs[4:8], snap.joint_positions)
        np.testing.assert_array_equal(obs[8:12], snap.joint_velocities)
        np.testing.assert_allclose(obs[12:15], snap.wind, rtol=1e-14)
        history.append(obs)
    h = np.array(history)
    dt = 0.01
    # The five-point difference of 10 ms errs by about theta omega^5 dt^4 / 30 ~ 2e-7 rad/s for the
    # box's fast mode (omega ~ 6.3 rad/s, theta ~ 0.05 rad).
    a = h[:, 0:2]
    rate = (-a[4:] + 8.0 * a[3:-1] - 8.0 * a[1:-3] + a[:-4]) / (12.0 * dt)
    np.testing.assert_allclose(h[2:-2, 2:4], rate, atol=2e-6)
    assert np.max(np.abs(h[:, 2:4])) > 0.05  # it swings


def test_inactive_sims_stand_still_and_bad_inputs_are_refused() -> None:
    """Sims masked out keep their state; NaN or absurd inputs are InputErrors and advance nothing."""
    p = _params()
    batch = Batch(p, 2)
    batch.advance(np.full((2, 4), 0.1), np.zeros((2, 3)), only=np.array([True, False]))
    assert batch.time_ns.tolist() == [10_000_000, 0]
    assert batch.qd[1].tolist() == [0.0] * 4 and batch.qd[0, 0] > 0.0
    before = batch.y.copy()
    with pytest.raises(InputError, match='not finite'):
        batch.advance(np.full((2, 4), math.nan), np.zeros((2, 3)))
    with pytest.raises(InputError, match='absurd'):
        batch.advance(np.zeros((2, 4)), np.full((2, 3), 100.0))
    np.testing.assert_array_equal(batch.y, before)
    with pytest.raises(InputError, match='at least one'):
        Batch(p, 0)


def test_a_failing_sim_is_named_and_the_batch_kept() -> None:
    """An integrator failure or a divergence in one sim raises naming it, and no sim of the batch advances."""
    from crane_wind_sim.core import DivergenceError, IntegrationError

    batch = Batch(_params('integrator.max_steps_per_tick:=1'), 2)
    before = batch.y.copy()
    with pytest.raises(IntegrationError, match=r'simulation 0 of the batch: step budget of 1 exhausted'):
        batch.advance_ticks(np.full((2, 4), 0.2), np.zeros((2, 3, 3)))
    np.testing.assert_array_equal(batch.y, before)
    assert batch.time_ns.tolist() == [0, 0]

    batch = Batch(_params(), 2)
    batch._energy[4] = -1.0
    with pytest.raises(DivergenceError, match=r'simulation 0 of the batch: energy blow-up at t = 0.01 s'):
        batch.advance_ticks(np.full((2, 4), 0.2), np.zeros((2, 3, 3)))
    assert batch.time_ns.tolist() == [0, 0] and batch.qd.tolist() == [[0.0] * 4] * 2
