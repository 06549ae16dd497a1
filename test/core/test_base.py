"""The moving base (core/base.py): its kinematics, the analytic checks of issue 25, the invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim.core import BaseParams, InputError, Simulation
from crane_wind_sim.core.base import B_A, B_HEAVE, B_ON, B_P, B_PITCH, B_ROLL, B_T, B_TILT, B_V, BASE_SIZE, moved
from crane_wind_sim.core.crane import boom_tip
from crane_wind_sim.scenarios.offline import Scheduled, replay

from .support import G, params


def _block() -> np.ndarray:
    b = np.zeros(BASE_SIZE)
    b[B_ON] = 1.0
    b[B_P:B_P + 3] = (0.3, -0.2, 0.1)
    b[B_V:B_V + 3] = (0.5, 0.2, -0.1)
    b[B_A:B_A + 3] = (0.4, -0.3, 0.2)
    b[B_T] = 1.7
    b[B_HEAVE:B_HEAVE + 3] = (0.8, 0.9, 0.3)
    b[B_ROLL:B_ROLL + 3] = (0.1, 1.1, -0.4)
    b[B_PITCH:B_PITCH + 3] = (0.07, 0.7, 1.2)
    b[B_TILT:B_TILT + 2] = (0.05, -0.03)
    return b


def test_moved_derivatives_are_exact() -> None:
    """The moved tip's velocity and acceleration are the derivatives of its position (central differences, 1e-7)."""
    b = _block()
    q0, qd, qdd = np.array([0.4, 8.0, 0.3, 3.0]), np.array([0.2, 0.1, -0.05, 0.0]), np.array([0.05, -0.1, 0.02, 0.0])

    def world(t: float) -> tuple:
        q = q0 + qd * t + 0.5 * qdd * t * t
        tip = boom_tip(q, qd + qdd * t, qdd, 1.25, 1.55)
        return moved(b, 0, t, *tip)

    h = 1e-4
    pos, vel, acc = world(0.0)
    plus, minus = world(h)[0], world(-h)[0]
    np.testing.assert_allclose(vel, (np.array(plus) - np.array(minus)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(acc, (np.array(plus) - 2 * np.array(pos) + np.array(minus)) / (h * h), atol=1e-5)
    np.testing.assert_allclose(acc, (np.array(world(h)[1]) - np.array(world(-h)[1])) / (2 * h), atol=1e-7)


def test_constant_acceleration_swing_and_tension() -> None:
    """A base accelerating at a holds the load at atan(a/g) behind the tip, with T = m sqrt(g^2 + a^2).

    The load starts at that angle with the base at rest: in the base frame it is at its relative
    equilibrium, which a correct model keeps. Exact in exact arithmetic; 1e-9 leaves room for the
    integrator's error (rtol 1e-10 per step, no swing to amplify it) and round-off, and is far
    below what a missing or wrong acceleration term gives (the load would swing by ~theta).
    """
    a, mass = 1.5, 10.0
    theta = math.atan(a / G)
    sim = Simulation(params(mass=mass, rope_angles=(0.0, theta)))
    sim.set_base_acceleration((a, 0.0, 0.0))
    rec = sim.advance(2000).records()  # 20 s: the base is at 30 m/s
    d = rec['position'] - rec['boom_tip']
    angles = np.arctan2(-d[:, 0], -d[:, 2])
    np.testing.assert_allclose(angles, theta, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(rec['tension'], mass * math.hypot(G, a), rtol=1e-9)
    np.testing.assert_allclose(rec['base_velocity'][-1], (20.0 * a, 0.0, 0.0), rtol=1e-12)


def test_heave_tension() -> None:
    """A heave A sin(w t) (z up) of the base with the load hanging still gives T = m (g - A w^2 sin(w t)).

    The rope stays vertical, so the load follows the tip's vertical acceleration -A w^2 sin(w t)
    exactly; 1e-9 of m g covers the integrator's error.
    """
    amp, period, mass = 0.5, 6.0, 10.0
    w = 2.0 * math.pi / period
    sim = Simulation(params(mass=mass, base=BaseParams(heave_amplitude=amp, heave_period=period)))
    ticks = sim.advance(1200)
    t = ticks.times_ns() * 1e-9
    rec = ticks.records()
    np.testing.assert_allclose(rec['tension'], mass * (G - amp * w * w * np.sin(w * t)), rtol=0.0, atol=1e-9 * mass * G)
    tip0 = boom_tip((0.5 * math.pi, 8.0, 0.0, 2.0), (0,) * 4, (0,) * 4, 1.25, 1.55)[0]
    np.testing.assert_allclose(rec['boom_tip'][:, 2], tip0[2] + amp * np.sin(w * t), atol=1e-12)


def test_constraint_holds_on_a_rough_sea() -> None:
    """Heave, roll, pitch, tilt, a driven base and a slewing, hoisting crane: | |d| - chi | < 1e-6 m, a unit quaternion."""
    base = BaseParams(heave_amplitude=1.0, heave_period=7.0, roll_amplitude=0.08, roll_period=9.0, roll_phase=0.3,
                      pitch_amplitude=0.05, pitch_period=5.5, tilt=(0.02, -0.01))
    sim = Simulation(params(mass=500.0, size=(2.0, 1.0, 0.8), hook=None, length=4.0, base=base))
    sim.set_base_acceleration((0.2, -0.1, 0.0))
    sim.command_velocity('slew', 0.1)
    sim.command_velocity('winch', 0.05)
    sim.set_wind((8.0, 2.0, 0.0))
    worst = 0.0
    for _ in range(60):
        sim.command_velocity('slew', 0.1)
        sim.command_velocity('winch', 0.05)
        rec = sim.advance(100).records()
        worst = max(worst, float(np.abs(rec['constraint_error']).max()))
        np.testing.assert_allclose(np.linalg.norm(rec['orientation'], axis=1), 1.0, atol=1e-12)
    assert worst < 1e-6
    assert abs(sim.snapshot().position[0] - 0.0) > 1.0  # the base really went somewhere


def test_blocks_replay_tick_by_tick() -> None:
    """A moving base in one block, tick by tick and from its schedule: the same records, bit for bit."""
    p = params(base=BaseParams(heave_amplitude=0.4, heave_period=5.0, roll_amplitude=0.05, roll_period=8.0))

    def inputs(sim: Simulation, k: int) -> None:
        if k == 10:
            sim.set_base_acceleration((0.5, 0.0, 0.1))
        if k == 150:
            sim.set_base_acceleration((0.0, -0.3, 0.0))

    one = Simulation(p)
    rows = []
    for k in range(300):
        inputs(one, k)
        rows.append(one.advance().rows[0])
    block = Simulation(p)
    held = block.plan(300, lambda k: inputs(block, k))
    ticks = block.advance(held=held)
    np.testing.assert_array_equal(ticks.rows, np.array(rows))
    again = Simulation(p)
    rows2 = np.concatenate([t.rows for t in replay(again, Scheduled(held), ticks=300, block_ticks=64,
                                                   snapshots=True)])
    np.testing.assert_array_equal(rows2, np.array(rows))


def test_still_base_is_not_evaluated() -> None:
    """With no base input, no sea state and no tilt, the records hold a base at rest and the flag is off."""
    sim = Simulation(params())
    assert sim._args[len(sim._args) - BASE_SIZE + B_ON] == 0.0
    rec = sim.advance(5).records()
    assert not rec['base_position'].any() and not rec['base_velocity'].any()
    np.testing.assert_array_equal(rec['base_time'], np.arange(1, 6) * sim.params.integrator.dt_ns * 1e-9)


def test_absurd_base_acceleration_refused() -> None:
    """A base acceleration that is not finite or above 100 m/s^2 is refused, naming what."""
    sim = Simulation(params())
    with pytest.raises(InputError, match='base acceleration'):
        sim.set_base_acceleration((math.nan, 0.0, 0.0))
    with pytest.raises(InputError, match='absurd'):
        sim.set_base_acceleration((0.0, 0.0, 200.0))
