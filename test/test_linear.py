"""Tests of linearize(): the swing modes of physics.md, the equilibrium under wind, and an LQR designed on it."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

from crane_wind_sim import config, linearize
from crane_wind_sim.control import InputShaper, swing_frequency, zvd_impulses
from crane_wind_sim.control.cycle import RAMP_S, Move, cycle_velocities
from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.design.linear import OperatingPoint, minimal_state
from crane_wind_sim.scenarios.builtin import SCENARIOS
from crane_wind_sim.sweep.metrics import residual_swing


def _params(scenario: str, *overrides: str):
    return config.to_sim_params(config.resolve([SCENARIOS[scenario].param_path()], list(overrides)))


def _periods(a: np.ndarray) -> list[float]:
    """Return the periods of the oscillatory modes of A, each once, sorted."""
    ev = np.linalg.eigvals(a)
    return sorted(2.0 * math.pi / e.imag for e in ev if e.imag > 1e-6)


def _compound_pendulum_periods(rope: float, h: float, k2: float, g: float = 9.81) -> list[float]:
    """Return the two periods of L k^2 w^4 - g (h^2 + k^2 + L h) w^2 + g^2 h = 0 (physics.md)."""
    roots = np.roots([rope * k2, -g * (h * h + k2 + rope * h), g * g * h])
    return sorted(2.0 * math.pi / math.sqrt(r) for r in roots.real)


def test_wind_tunnel_box_has_the_compound_pendulum_modes() -> None:
    """The box on 0.28 m swings at physics.md's periods: 1.1337/0.3538 s in x-z, 1.1288/0.2217 s in y-z."""
    p = _params('paper-wind-tunnel')
    model = linearize(p, joints=())
    a, b, c = p.load.size
    h = c / 2.0
    xz = _compound_pendulum_periods(p.rope.length, h, (a * a + c * c) / 12.0)
    yz = _compound_pendulum_periods(p.rope.length, h, (b * b + c * c) / 12.0)
    periods = _periods(model.A)
    # Central differences of the core's right-hand side: 1e-7 relative leaves room for their error.
    np.testing.assert_allclose(periods, sorted(xz + yz), rtol=1e-7)
    # physics.md gives them to 0.1 ms.
    np.testing.assert_allclose(sorted(xz + yz), [0.2217, 0.3538, 1.1288, 1.1337], atol=5e-5)
    ev = np.linalg.eigvals(model.A)
    assert np.max(np.abs(ev.real)) < 1e-8  # no damping without relative-velocity drag
    assert np.sum(np.abs(ev) < 1e-6) == 2  # yaw: no restoring torque on a single rope
    assert model.A.shape == (10, 10) and model.B.shape == (10, 3) and not model.D.any()
    system = control.ss(*model)  # python-control takes the model as it is
    np.testing.assert_allclose(sorted(np.abs(control.poles(system))), sorted(np.abs(ev)), rtol=1e-12, atol=1e-12)


def test_point_mass_swings_at_the_simple_pendulum_period() -> None:
    """With the hook at the centre of mass the swing is 2 pi sqrt(L/g), for rope angles about both axes."""
    p = _params('paper-crane-cycle', 'load.hook_offset:=[0.0, 0.0, 0.0]')
    periods = _periods(linearize(p).A)
    expected = 2.0 * math.pi * math.sqrt(p.rope.length / p.gravity)
    np.testing.assert_allclose(periods, [expected, expected], rtol=1e-7)


def test_equilibrium_under_steady_wind() -> None:
    """Under a steady wind the rope leans by tan(theta) = F/(m g) and the box tilts with it (the rope through the centre of mass)."""
    p = _params('paper-crane-cycle')
    wind = 12.0
    model = linearize(p, OperatingPoint(wind=(wind, 0.0, 0.0)))
    a, b, c = p.load.size
    m, g = p.load.mass, p.gravity

    def balance(theta: float) -> float:
        # The box tilted by theta about y shows b c cos + a b sin to a wind along x (eq. 15).
        area = b * c * math.cos(theta) + a * b * math.sin(theta)
        return math.tan(theta) - 0.5 * 1.225 * p.load.drag_coefficient * area * wind**2 / (m * g)

    theta = brentq(balance, 0.0, 0.5, xtol=1e-15)
    x0 = dict(zip(model.states, model.x0))
    assert x0['theta_y'] == pytest.approx(-theta, abs=1e-10)  # leaning towards +x is negative theta_y
    assert x0['rot_y'] == pytest.approx(-theta, abs=1e-10)
    assert abs(x0['theta_x']) < 1e-12 and abs(x0['rot_x']) < 1e-12
    # Wind now has an effect to first order: a gust pushes the load downwind.
    assert model.B[model.states.index('theta_y_rate'), model.inputs.index('wind_x')] < 0.0


def test_linear_model_follows_the_simulator_for_a_small_swing() -> None:
    """Released from a 0.01 rad rope angle, the simulator and exp(A t) agree to the order of the swing squared."""
    p = _params('paper-crane-cycle', 'initial.rope_angles:=[0.01, -0.01]')
    model = linearize(p)
    sim = Simulation(p)
    x_start = minimal_state(p, model, sim.state, *sim.joints)
    worst = swing = 0.0
    for k in range(1, 301):  # 3 s: most of a slow period
        sim.advance()
        x = minimal_state(p, model, sim.state, *sim.joints)
        predicted = expm(model.A * k * 0.01) @ x_start
        worst = max(worst, float(np.max(np.abs(x[:4] - predicted[:4]))))
        swing = max(swing, float(np.max(np.abs(x[:2]))))
    # Nonlinear terms are of order theta^2 ~ 1e-4 of the 0.01 rad amplitude: 2e-5 rad is well inside.
    assert worst < 2e-5
    assert swing > 9e-3  # it did swing


def _swing_after(p, command, until: float, since: float) -> tuple[float, float]:
    """Return (residual swing after since, final slew) of a run commanding slew velocity command(t, sim)."""
    sim = Simulation(p)
    dt = p.integrator.dt_ns * 1e-9
    tx, ty = [], []
    for k in range(round(until / dt)):
        sim.command_velocity('slew', command(k * dt, sim))
        sim.advance()
        if (k + 1) * dt > since:
            snap = sim.snapshot()
            d = np.subtract(snap.hook, snap.boom_tip)
            tx.append(math.atan2(d[1], math.hypot(d[0], d[2])))
            ty.append(math.atan2(-d[0], -d[2]))
    return residual_swing(tx, ty), sim.joints[0][0]


def test_lqr_designed_on_the_model_stops_a_slew_with_less_swing_than_zvd() -> None:
    """An LQR on the linear model, run on the simulator, leaves less swing after a 90 deg slew than a ZVD shaper."""
    p = _params('paper-crane-cycle')
    model = linearize(p, joints=('slew',))
    # Slewing at 90 deg moves the tip along x: the x-z swing is what the slew's acceleration drives.
    names = ('theta_y', 'rot_y', 'theta_y_rate', 'omega_y', 'slew', 'slew_rate')
    idx = [model.states.index(n) for n in names]
    a = model.A[np.ix_(idx, idx)]
    b = model.B[idx, :1]
    assert np.linalg.matrix_rank(control.ctrb(a, b)) == len(idx)
    gain, _, poles = control.lqr(a, b, np.diag([200.0, 50.0, 20.0, 5.0, 10.0, 1.0]), np.array([[1.0]]))
    assert np.all(poles.real < 0.0)
    dt = p.integrator.dt_ns * 1e-9
    move = Move('slew', 1.0, 1.0 + (math.pi / 2) / 0.2 + RAMP_S, 0.2)
    target = p.crane.initial_slew + math.pi / 2

    # The operator's trapezoid, as the actuator makes it, is the LQR's reference.
    ref = Simulation(p)
    reference = []
    for k in range(round(40.0 / dt) + 1):
        ref.command_velocity('slew', cycle_velocities(k * dt, [move])[0])
        q, qd = ref.joints
        reference.append((q[0], qd[0]))
        ref.advance()

    def lqr(t: float, sim: Simulation) -> float:
        k = round(t / dt)
        x = minimal_state(p, model, sim.state, *sim.joints)[idx]
        x_ref = np.zeros(len(idx))
        x_ref[4] = reference[k][0] - p.crane.initial_slew
        x_ref[5] = reference[k][1]
        feedforward = (reference[k + 1][1] - reference[k][1]) / dt
        acceleration = feedforward - float(gain[0] @ (x - x_ref))
        return sim.joints[1][0] + acceleration * dt  # the actuator reaches it within the tick

    # ZVD tuned to the slow x-z mode of the box (physics.md: k^2 about y).
    la, _, lc = p.load.size
    shaper = InputShaper(zvd_impulses(swing_frequency(p.rope.length, lc / 2, (la * la + lc * lc) / 12)))
    settled = move.end + shaper.duration + 1.0
    zvd_swing, zvd_slew = _swing_after(
        p, lambda t, _: shaper.update(t, cycle_velocities(t, [move])[0]), settled + 15.0, settled)
    lqr_swing, lqr_slew = _swing_after(p, lqr, settled + 15.0, settled)
    assert zvd_slew == pytest.approx(target, abs=2e-3) and lqr_slew == pytest.approx(target, abs=2e-3)
    assert lqr_swing < 0.75 * zvd_swing, (lqr_swing, zvd_swing)


def test_elastic_rope_and_unknown_joints_are_refused() -> None:
    """Minimal coordinates need the rigid rope; joints are named as everywhere."""
    with pytest.raises(ParameterError, match='rigid'):
        linearize(_params('paper-crane-cycle', 'rope.model:=elastic'))
    with pytest.raises(ParameterError, match='boom'):
        linearize(_params('paper-crane-cycle'), joints=('boom',))


@pytest.mark.parametrize(('override', 'name'), [
    ('base.heave.amplitude:=0.5', r'base\.heave\.amplitude'),
    ('base.roll.amplitude:=0.05', r'base\.roll\.amplitude'),
    ('base.pitch.amplitude:=0.05', r'base\.pitch\.amplitude'),
    ('base.tilt:=[0.0, 0.02]', r'base\.tilt'),
])
def test_a_moving_or_tilted_base_is_refused_naming_the_parameter(override: str, name: str) -> None:
    """A sea state (a harmonic with a period) or a tilt: no hanging equilibrium on a level, still base."""
    period = [f'base.{override.split(".")[1]}.period:=6.0'] if 'amplitude' in override else []
    with pytest.raises(ParameterError, match=name):
        linearize(_params('paper-crane-cycle', override, *period))


def test_a_harmonic_that_is_off_is_not_refused() -> None:
    """An amplitude with period 0 is off (core/base.py): the model is the still base's, exactly."""
    still = linearize(_params('paper-crane-cycle'))
    off = linearize(_params('paper-crane-cycle', 'base.heave.amplitude:=0.5'))
    for a, b in zip(off, still):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize('hook', [False, True])
def test_the_outrigger_feature_leaves_the_model_unchanged(hook: bool) -> None:
    """stability.enabled computes the pad reactions after the motion: A, B, C, D and x0 are the same, exactly."""
    extra = ['hook.mass:=40.0', 'sling.length:=2.0'] if hook else []
    op = OperatingPoint(wind=(6.0, 2.0, 0.0))
    plain = linearize(_params('paper-crane-cycle', *extra), op, joints=('slew', 'luff'))
    stable = linearize(_params('paper-crane-cycle', 'stability.enabled:=true', *extra), op, joints=('slew', 'luff'))
    assert stable.states == plain.states and stable.outputs == plain.outputs
    for a, b in zip((*stable, stable.x0, stable.y0), (*plain, plain.x0, plain.y0)):
        np.testing.assert_array_equal(a, b)
