"""Tests of the divergence guard: non-finite states and energy blow-ups refused at their tick."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crane_wind_sim import config
from crane_wind_sim.core import DivergenceError, IntegrationError, Simulation
from crane_wind_sim.core.divergence import check_state, kinetic_energy, kinetic_energy_bound
from crane_wind_sim.core.inputs import ABSURD_WIND
from crane_wind_sim.core.kernel import MIN_TIP_HEIGHT
from crane_wind_sim.core.stepper import BUDGET, NON_FINITE, StepStats, check
from crane_wind_sim.scenarios.builtin import SCENARIOS


def bound(params) -> float:
    """Return the energy bound the simulation uses for params."""
    return kinetic_energy_bound(params, max_wind=ABSURD_WIND, min_tip_height=MIN_TIP_HEIGHT)


def scenario(name: str, *overrides: str):
    """Return a shipped scenario's parameters with overrides."""
    return config.to_sim_params(config.resolve([SCENARIOS[name].param_path()], list(overrides)))


def test_bound_of_a_still_pendulum_is_the_formula() -> None:
    """No air, a crane that only hoists: E_b = 1/2 m (2 * 2 sqrt(G L) + v_winch + v_tip)^2 by hand."""
    p = scenario('paper-wind-tunnel', 'air.density:=0.0')
    # Tunnel joints: R0 = 0, zero jib; speeds 1, accelerations 1: tip speed 2, tip acceleration 8.
    field = 9.81 + 8.0
    length = 0.28 + 0.035  # the winch's upper limit and the hook offset (top-face centre)
    speed = 2.0 * 2.0 * math.sqrt(field * length) + 1.0 + 2.0
    assert bound(p) == pytest.approx(0.5 * 0.133 * speed**2, rel=1e-12)


def test_physical_extremes_stay_far_below_the_bound() -> None:
    """Under the absurd-wind limit itself, slewing and hoisting, the loads reach a few % of E_b at most."""
    for name, limit in (('paper-crane-cycle', 0.01), ('paper-wind-tunnel', 0.1)):
        p = scenario(name)
        sim = Simulation(p)
        sim.set_wind((ABSURD_WIND, 0.0, 0.0))
        worst = 0.0
        for k in range(1500):
            if k % 300 == 0:
                sim.command_velocity('slew', 0.3 if k % 600 else -0.3)
                sim.command_velocity('winch', -0.3 if k % 600 else 0.3)
            sim.advance()
            worst = max(worst, kinetic_energy(sim.state, p.load.mass, p.load.principal_inertia))
        assert worst < limit * bound(p), (name, worst / bound(p))


def test_check_state_names_the_cause() -> None:
    """A NaN or inf is 'non-finite'; energy above the bound is a blow-up with its figures; at it, nothing."""
    y = np.zeros(13)
    y[6] = 1.0
    y[3] = 10.0  # 1/2 * 2 kg * 100 = 100 J
    check_state(y, 2.0, (1.0, 1.0, 1.0), 100.0, 1.0)
    with pytest.raises(DivergenceError, match=r'^energy blow-up at t = 1\.25 s: kinetic energy 100 J above the bound '
                                              r'99\.9 J of the parameters \(load speed 10 m/s, spin 0 rad/s\)$'):
        check_state(y, 2.0, (1.0, 1.0, 1.0), 99.9, 1.25)
    y[11] = math.nan
    with pytest.raises(DivergenceError, match=r'^non-finite state at t = 2 s$'):
        check_state(y, 2.0, (1.0, 1.0, 1.0), math.inf, 2.0)


def test_stepper_non_finite_is_a_divergence_and_a_budget_is_not() -> None:
    """The integrator's NON_FINITE status raises DivergenceError; running out of steps a plain IntegrationError."""
    with pytest.raises(DivergenceError, match='non-finite state at t = 0.5 s'):
        check(NON_FINITE, 0.5, 1e-3, math.nan, 100)
    with pytest.raises(IntegrationError, match='step budget of 100 exhausted') as info:
        check(BUDGET, 0.5, 1e-3, 2.0, 100)
    assert not isinstance(info.value, DivergenceError)


def test_spin_beyond_the_bound_is_refused_at_the_first_tick_and_the_state_kept() -> None:
    """A box spinning at 1e4 rad/s (a valid initial value) cannot be: the first tick is refused."""
    sim = Simulation(scenario('paper-crane-cycle', 'initial.angular_velocity:=[0.0, 0.0, 10000.0]'))
    before = sim.state
    with pytest.raises(DivergenceError, match=r'energy blow-up at t = 0\.01 s: .* spin 1e\+04 rad/s'):
        sim.step()
    assert sim.time_ns == 0
    np.testing.assert_array_equal(sim.state, before)


def test_nan_from_the_integrator_is_refused_and_the_state_kept() -> None:
    """An integrator that returns NaN at its third tick: that tick raises, the second tick's state stays."""
    calls = []

    def faulty(f, t0, y0, t1, *, rtol, atol, first_step=None, max_steps=10000):
        calls.append(t1)
        y = np.array(y0, dtype=float)
        if len(calls) >= 3:
            y[0] = math.nan
        return y, StepStats(1, 0, 7, t1)

    sim = Simulation(scenario('paper-wind-tunnel'), integrator=faulty)
    sim.step()
    kept = sim.step()
    with pytest.raises(DivergenceError, match=r'^non-finite state at t = 0\.03 s$'):
        sim.step()
    assert sim.time_ns == 20_000_000
    assert sim.snapshot() == kept


def test_loose_tolerances_on_a_stiff_rope_blow_up_and_are_caught_before_overflow() -> None:
    """A steel-bar elastic rope at rtol = atol = 0.1: refused the tick the energy passes the bound, never inf."""
    p = scenario('paper-crane-cycle', 'rope.model:=elastic', 'rope.stiffness:=1.0e12',
                 'integrator.rtol:=0.1', 'integrator.atol:=0.1')
    sim = Simulation(p)
    sim.set_wind_speed(20.0)
    e_b = bound(p)
    for _ in range(500):
        try:
            snap = sim.step()
        except DivergenceError as exc:
            assert str(exc).startswith(f'energy blow-up at t = {(sim.time_ns + 10_000_000) * 1e-9:.9g} s')
            break
        assert all(math.isfinite(v) for v in snap.position + snap.velocity)
    else:
        pytest.fail('no divergence in 500 ticks')
    assert kinetic_energy(sim.state, p.load.mass, p.load.principal_inertia) <= e_b  # the kept state is good
    with pytest.raises(DivergenceError):
        sim.step()  # the same tick from the same state: refused again


SLOW = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SLOW
@given(st.floats(0.1, 5000.0), st.tuples(*[st.floats(0.05, 4.0)] * 3), st.floats(0.5, 20.0),
       st.floats(0.0, ABSURD_WIND), st.floats(-math.pi, math.pi))
def test_no_physical_run_trips_the_guard(mass, size, length, speed, direction) -> None:
    """Any box on any rope under any accepted wind while the crane slews: never a divergence, well below E_b."""
    p = scenario('paper-crane-cycle', f'load.mass:={mass!r}', f'load.size:=[{size[0]!r}, {size[1]!r}, {size[2]!r}]',
                 f'rope.length:={length!r}', 'integrator.rtol:=1.0e-7', 'integrator.atol:=1.0e-9')
    sim = Simulation(p)
    sim.set_wind((speed * math.cos(direction), speed * math.sin(direction), 0.0))
    sim.command_velocity('slew', 0.3)
    for _ in range(100):
        sim.advance()
    assert kinetic_energy(sim.state, mass, p.load.principal_inertia) < 0.2 * bound(p)
