"""The analytic checks of physics.md through the fixed-rate simulation (time domain)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from crane_wind_sim.core import InputError, JointLimits, Simulation
from crane_wind_sim.core.crane import boom_tip

from .support import G, params, period, record, swing_angle


def test_energy_and_vertical_angular_momentum_conserved() -> None:
    """Fixed tip, no wind: a tumbling box keeps its energy and L_z about the tip, to 1e-8 relative."""
    sim = Simulation(
        params(mass=20.0, size=(0.8, 0.5, 0.3), hook=(0.1, -0.05, 0.15), length=1.5,
               rope_angles=(0.3, -0.2), bryant=(0.2, -0.1, 0.4), omega=(0.6, -0.4, 1.5))
    )
    tip = sim.snapshot().boom_tip
    e0 = sim.model.energy(sim.state)
    l0 = sim.model.angular_momentum(sim.state, tip)[2]
    scale_e = 20.0 * G * 1.5
    energies, momenta = [], []
    for _ in range(2000):
        sim.step()
        energies.append(sim.model.energy(sim.state))
        momenta.append(sim.model.angular_momentum(sim.state, tip)[2])
    assert np.max(np.abs(np.array(energies) - e0)) < 1e-8 * scale_e
    assert np.max(np.abs(np.array(momenta) - l0)) < 1e-8 * max(1.0, abs(l0))
    # The motion is not trivial: the box really swings and spins.
    assert np.hypot(*(np.array(sim.snapshot().position[:2]) - tip[:2])) > 0.05
    assert abs(sim.snapshot().angular_velocity[2]) > 0.1


def test_point_mass_period() -> None:
    """A point mass at 0.01 rad swings with 2 pi sqrt(L/g) (1 + theta0^2/16), to 1e-5."""
    length, theta0 = 2.0, 0.01
    sim = Simulation(params(length=length, rope_angles=(theta0, 0.0), rate_hz=200.0))
    r = record(sim, 30.0)
    x = r['p'][:, 1] - r['tip'][:, 1]
    got = period(r['t'], x, r['v'][:, 1])
    expected = 2 * math.pi * math.sqrt(length / G) * (1 + theta0**2 / 16)
    assert got == pytest.approx(expected, rel=1e-5)


def test_compound_pendulum_slow_mode_period() -> None:
    """The wind-tunnel box released in its slow x-z mode shape swings with 1.1337 s, to 1e-4."""
    # Slow mode of the planar box: rope angle t1 and body tilt t2 with t2/t1 from the linear
    # equations (physics.md quartic); a small amplitude keeps it linear.
    m, a, c, length = 0.133, 0.1, 0.07, 0.28
    h = c / 2
    k2 = (a * a + c * c) / 12
    w2 = (2 * math.pi / 1.1336915303245407) ** 2
    # Linearised planar equations: (L t1'' + h t2'') + g t1 = 0 and k2 t2'' = -g h (t2 - t1) + ...
    # Use the ratio from the rotational equation: k2 t2'' = h (g t1 ... ) -> solve numerically below.
    ratio = _mode_ratio(w2, length, h, k2)
    t1 = 0.005
    sim = Simulation(
        params(mass=m, size=(a, 0.03, c), hook=None, length=length, rope_angles=(0.0, -t1),
               bryant=(0.0, -t1 * ratio, 0.0), rate_hz=400.0)
    )
    r = record(sim, 12.0)
    x = r['p'][:, 0] - r['tip'][:, 0]
    assert period(r['t'], x, r['v'][:, 0]) == pytest.approx(1.1336915303245407, rel=1e-4)


def _mode_ratio(w2: float, length: float, h: float, k2: float) -> float:
    # Planar box: rope angle t1, body angle t2 (both from vertical). Hook x = L t1, CoM x = L t1 + h t2.
    # Translation: x'' = -g t1 (horizontal tension component / m, small angles).
    # Rotation about the CoM: k2 t2'' = -g h (t2 - t1).
    # Mode: -w2 (L t1 + h t2) = -g t1  ->  t2/t1 = (g - w2 L) / (w2 h).
    return (G - w2 * length) / (w2 * h)


def test_tension_at_bottom_of_swing() -> None:
    """A point mass released from rest at theta0 pulls T = m g (3 - 2 cos theta0) at the bottom."""
    theta0, mass = 0.5, 10.0
    sim = Simulation(params(mass=mass, rope_angles=(theta0, 0.0), rate_hz=1000.0))
    r = record(sim, 1.0)
    assert r['T'].max() == pytest.approx(mass * G * (3 - 2 * math.cos(theta0)), rel=2e-6)
    assert r['T'][0] == pytest.approx(mass * G * math.cos(theta0), rel=1e-9)


def test_hoisting_swing_equation() -> None:
    """Paying out while swinging follows L theta'' + 2 L' theta' + g sin theta = 0, to 1e-6 rad."""
    length0, a, v = 2.0, 0.3, 0.3
    sim = Simulation(params(length=length0, rope_angles=(0.2, 0.0)))
    sim.command_velocity('winch', v)
    r = record(sim, 8.0)

    def rope(t: float) -> tuple[float, float]:
        if t < v / a:
            return length0 + 0.5 * a * t * t, a * t
        return length0 + 0.5 * v * v / a + v * (t - v / a), v

    def f(t, y):
        length, rate = rope(t)
        return [y[1], -(2 * rate * y[1] + G * math.sin(y[0])) / length]

    ref1 = solve_ivp(f, (0, 1.0), [0.2, 0.0], method='DOP853', rtol=1e-12, atol=1e-14, dense_output=True)
    ref2 = solve_ivp(f, (1.0, 8.0), ref1.y[:, -1], method='DOP853', rtol=1e-12, atol=1e-14,
                     dense_output=True)
    theta = swing_angle(r['tip'], r['p'], 1)
    expected = np.where(r['t'] <= 1.0, ref1.sol(np.minimum(r['t'], 1.0))[0], ref2.sol(np.maximum(r['t'], 1.0))[0])
    np.testing.assert_allclose(theta, expected, atol=1e-6)
    np.testing.assert_allclose(r['q'][:, 3], [rope(t)[0] for t in r['t']], atol=1e-12)


def test_hoisting_tension_through_the_ramp() -> None:
    """Paying out from rest without swing: T = m (g - chi'') in the ramp, m g at constant speed."""
    sim = Simulation(params(mass=50.0))
    sim.command_velocity('winch', 0.3)
    r = record(sim, 2.0)
    ramp = (r['t'] > 0.0) & (r['t'] < 1.0 - 1e-9)
    cruise = r['t'] > 1.0 + 1e-9
    np.testing.assert_allclose(r['T'][ramp], 50.0 * (G - 0.3), rtol=1e-8)
    np.testing.assert_allclose(r['T'][cruise], 50.0 * G, rtol=1e-8)


def test_residual_swing_after_trapezoidal_move() -> None:
    """A trapezoidal tip move leaves a swing of (4a/g)|sin(w Tr/2) sin(w (Tr+Tc)/2)|, to 0.5 %."""
    length, vel, acc, cruise = 2.0, 0.05, 0.1, 1.7
    limits = (JointLimits(-1e6, 1e6, 0.3, 0.4), JointLimits(4.0, 20.0, 0.2, acc),
              JointLimits(0.0, 1.4, 0.05, 0.05), JointLimits(0.1, 40.0, 0.3, 0.3))
    sim = Simulation(params(length=length, rate_hz=200.0, limits=limits))
    ramp = vel / acc
    sim.command_velocity('telescope', vel)
    while sim.time_ns < round((ramp + cruise) * 1e9):
        sim.step()
    sim.command_velocity('telescope', 0.0)
    record(sim, ramp)
    r = record(sim, 4.0)
    assert np.all(r['qd'][:, 1] == 0.0)
    # The jib points along +y (slew 90 deg, luff 0): the tip moved along y.
    theta = swing_angle(r['tip'], r['p'], 1)
    w = math.sqrt(G / length)
    expected = 4 * acc / G * abs(math.sin(w * ramp / 2) * math.sin(w * (ramp + cruise) / 2))
    assert np.max(np.abs(theta)) == pytest.approx(expected, rel=5e-3)


def _profile(plan, t):
    """Return positions, velocities and accelerations of piecewise-constant-acceleration joints."""
    q, qd, qdd = [], [], []
    for x, segs in plan:
        v, start = 0.0, 0.0
        for dur, acc in segs:
            tau = min(dur, t - start)
            if t < start + dur:
                x, v = x + v * tau + 0.5 * acc * tau * tau, v + acc * tau
                break
            x, v = x + v * dur + 0.5 * acc * dur * dur, v + acc * dur
            start += dur
        q.append(x)
        qd.append(v)
        qdd.append(acc)
    return q, qd, qdd


def _point_mass_reference(sim_params, wind, plan):
    """Eq. 10-13 of the paper written out: m p'' = m g + F_w - T u, T from the rope constraint."""
    p = sim_params
    m = p.load.mass
    _, b, c = p.load.size
    area = b * c  # eq. 15 for the unrotated box in wind along +x
    force = 0.5 * p.aero.air_density * p.load.drag_coefficient * area * wind[0] ** 2
    gvec = np.array([force / m, 0.0, -G])

    def f(t, y):
        q, qd, qdd = _profile(plan, t)
        tip, tip_v, tip_a = boom_tip(tuple(q), tuple(qd), tuple(qdd), p.crane.pivot_radius, p.crane.pivot_height)
        d = y[0:3] - np.array(tip)
        dd = y[3:6] - np.array(tip_v)
        dist = np.linalg.norm(d)
        tension = m * (d @ (gvec - tip_a) + dd @ dd - q[3] * qdd[3] - qd[3] ** 2) / dist
        return np.concatenate([y[3:6], gvec - tension / m * d / dist])

    return f


def test_point_mass_reduction_matches_eq_10_to_13() -> None:
    """With h_B = 0 the centre of mass follows the paper's point-mass equations, to 1e-6 m."""
    sp = params(mass=1200.0, size=(2.21, 0.85, 0.85), length=3.0, cd=1.05, luff=math.radians(20))
    wind = (8.0, 0.0, 0.0)
    sim = Simulation(sp)
    sim.set_wind(wind)
    sim.command_velocity('slew', 0.2)
    sim.command_velocity('winch', 0.15)
    states = [sim.state]
    times = [0.0]
    for k in range(600):
        if sim.time_ns == 3_000_000_000:
            sim.command_velocity('slew', 0.0)
        sim.step()
        states.append(sim.state)
        times.append(sim.time_ns * 1e-9)
    plan = [
        (sp.crane.initial_slew, [(0.5, 0.4), (2.5, 0.0), (0.5, -0.4), (math.inf, 0.0)]),
        (sp.crane.initial_telescope, [(math.inf, 0.0)]),
        (sp.crane.initial_luff, [(math.inf, 0.0)]),
        (3.0, [(0.5, 0.3), (math.inf, 0.0)]),
    ]
    f = _point_mass_reference(sp, wind, plan)
    breaks = [0.0, 0.5, 3.0, 3.5, 6.0]  # where an acceleration jumps
    y = np.concatenate([states[0][0:3], states[0][3:6]])
    t_eval = np.array(times)
    got = np.array(states)[:, 0:3]
    ref = np.zeros_like(got)
    ref[0] = y[0:3]
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        sol = solve_ivp(f, (t0, t1), y, method='DOP853', rtol=1e-12, atol=1e-12, dense_output=True)
        mask = (t_eval > t0) & (t_eval <= t1 + 1e-12)
        ref[mask] = sol.sol(t_eval[mask]).T[:, 0:3]
        y = sol.y[:, -1]
    np.testing.assert_allclose(got, ref, atol=1e-6)
    assert np.ptp(got[:, 0]) > 1.0


def test_tick_size_does_not_matter() -> None:
    """Splitting ticks at acceleration jumps: 2.5 Hz ticks land where 200 Hz ticks do, to 1e-7 m."""
    finals = []
    for rate in (2.5, 200.0):
        sim = Simulation(params(mass=100.0, hook=(0.0, 0.0, 0.1), rate_hz=rate, rtol=1e-11, atol=1e-13))
        sim.set_wind((6.0, 2.0, 0.0))
        sim.command_velocity('slew', 0.2)
        sim.command_velocity('luff', 0.03)
        while sim.time_ns < 6_000_000_000:
            sim.step()
        finals.append(np.array(sim.snapshot().position))
    np.testing.assert_allclose(finals[0], finals[1], atol=1e-7)


@pytest.mark.slow
def test_constraint_drift_stays_below_a_micrometre_for_an_hour() -> None:
    """An hour of gusty wind and slewing back and forth at 100 Hz: | |d| - chi | < 1e-6 m throughout.

    The constraint error is sampled every second of sim time (3600 samples) and at the end. Each
    second runs as one block of the kernel (advance(100, inputs)), the inputs set before every tick.
    """
    sim = Simulation(params(mass=1200.0, size=(2.21, 0.85, 0.85), hook=None, length=3.0,
                            cd=1.05, rtol=1e-6, atol=1e-9, command_timeout=0.5))

    def inputs(_: int) -> None:
        k = sim.time_ns // 10_000_000
        t = k * 0.01
        sim.set_wind((12.0 + 6.0 * math.sin(0.7 * t) + 3.0 * math.sin(2.3 * t), 2.0 * math.sin(0.3 * t), 0.0))
        sim.command_velocity('slew', 0.2 if (k // 2000) % 2 == 0 else -0.2)

    worst = 0.0
    for _ in range(3600):
        sim.advance(100, inputs, snapshots=False)
        worst = max(worst, abs(sim.snapshot().constraint_error))
    assert sim.time_ns == 3600 * 10**9
    assert worst < 1e-6
    assert np.all(np.isfinite(sim.state))


def test_same_inputs_same_trajectory() -> None:
    """Two simulations fed the same inputs give bit-identical states."""
    runs = []
    for _ in range(2):
        sim = Simulation(params(hook=None, rope_angles=(0.1, 0.05), cd=1.0))
        for k in range(300):
            sim.set_wind((5.0 + math.sin(k * 0.1), 1.0, 0.0))
            if k == 50:
                sim.command_velocity('slew', 0.1)
            sim.step()
        runs.append(sim.state)
    assert np.array_equal(runs[0], runs[1])


def test_elastic_rope_static_stretch() -> None:
    """An elastic rope settles at stretch m g L / EA with T = m g."""
    sim = Simulation(params(mass=1000.0, model='elastic', length=2.0))
    for _ in range(100):
        snap = sim.step()
    ea = sim.params.rope.stiffness
    assert snap.tension == pytest.approx(1000.0 * G, rel=1e-6)
    assert snap.constraint_error == pytest.approx(1000.0 * G * 2.0 / ea, rel=1e-4)


def test_stale_command_falls_to_zero() -> None:
    """A velocity command older than commands.timeout falls to zero (dead man)."""
    sim = Simulation(params(command_timeout=0.5))
    sim.command_velocity('slew', 0.2)
    r = record(sim, 3.0)
    assert r['qd'][:, 0].max() > 0.15
    assert r['qd'][-1, 0] == 0.0
    assert sim.input_status().command_stale[0]


def test_bad_inputs_refused() -> None:
    """NaN, absurd or negative wind and unknown joints are refused with the problem named."""
    sim = Simulation(params())
    with pytest.raises(InputError, match=r'wind velocity is not finite'):
        sim.set_wind((math.nan, 0.0, 0.0))
    with pytest.raises(InputError, match=r'wind speed 1e\+06 m/s is absurd'):
        sim.set_wind_speed(1e6)
    with pytest.raises(InputError, match=r'wind speed must not be negative, got -3\.0 m/s'):
        sim.set_wind_speed(-3.0)
    with pytest.raises(InputError, match=r"unknown joint 'boom'"):
        sim.command_velocity('boom', 0.1)
    with pytest.raises(InputError, match=r'winch position command is not finite'):
        sim.command_position('winch', math.inf)
    assert sim.command_velocity('slew', 5.0) == pytest.approx(0.3)
    assert sim.command_position('luff', 3.0) == pytest.approx(1.4)
