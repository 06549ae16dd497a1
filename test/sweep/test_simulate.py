"""Tests of one sweep run against known cases (physics.md): still air, a steady wind, a trapezoidal move; its winds."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from crane_wind_sim import config
from crane_wind_sim.sweep import execute_run, run_def, simulate_run
from crane_wind_sim.sweep.runs import node_values
from crane_wind_sim.sweep.simulate import wind_series

from .support import look_tick_by_tick, spec_of

G = 9.81


def _doc(parameters: dict[str, Any], **top: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {'seed': 3, 'duration': 5.0, 'cycle': 'none',
                           'base': {'scenario': 'paper-crane-cycle'}, 'parameters': parameters}
    doc.update(top)
    return doc


def test_still_air_no_moves() -> None:
    """Calm and no moves: the rope hangs straight, the tension is m g, no swing, no wind limit passed."""
    spec = spec_of(_doc({'load.mass': 1200.0}))
    m = simulate_run(spec, run_def(spec, 0))
    assert m['max_deflection_rad'] < 1e-12
    assert m['residual_swing_rad'] < 1e-12
    assert m['max_tension_n'] == pytest.approx(1200.0 * G, rel=1e-12)
    assert m['min_tension_n'] == pytest.approx(1200.0 * G, rel=1e-12)
    assert m['dynamic_factor'] == pytest.approx(1.0, rel=1e-12)
    assert m['slack'] is False
    assert m['max_gust_mps'] == 0.0
    assert all(m[k] == 0.0 for k in ('time_above_10_s', 'time_above_17_s', 'time_above_20_s', 'time_above_en13000_s'))
    # Straight under the tip, at rho = R0 + l cos(beta): m over the rated load there.
    rho = 1.25 + 8.0 * math.cos(math.radians(20.0))
    rated = float(config.to_lift_params({}).chart.rated_load(rho))
    assert m['max_utilisation_radius_m'] == pytest.approx(rho, rel=1e-12)
    assert m['max_utilisation_pct'] == pytest.approx(100.0 * 1200.0 / rated, rel=1e-12)


def test_steady_wind_deflection_is_the_static_angle() -> None:
    """A steady wind reached slowly: the rope settles at tan(theta) = F / (m g), T = sqrt((m g)^2 + F^2).

    The box tilts with the rope (the rope line passes through its centre of mass), so the area across
    the wind is b c cos(theta) + a b sin(theta) (eq. 15); aerodynamic damping takes the ramp's
    residual swing out.
    """
    mass, speed, (a, b, c) = 100.0, 15.0, (2.21, 0.85, 0.85)
    spec = spec_of(_doc(
        {'load.mass': mass, 'wind.mean': speed, 'aero.relative_velocity': True},
        warmup=40.0, duration=10.0,
    ))
    m = simulate_run(spec, run_def(spec, 0))

    def force(theta: float) -> float:
        return 0.5 * 1.225 * 1.05 * (b * c * math.cos(theta) + a * b * math.sin(theta)) * speed**2

    theta = brentq(lambda x: math.tan(x) - force(x) / (mass * G), 0.0, 1.0)
    assert m['max_deflection_rad'] == pytest.approx(theta, rel=0.01)
    assert m['max_tension_n'] == pytest.approx(math.hypot(mass * G, force(theta)), rel=0.01)
    assert m['time_above_10_s'] == pytest.approx(10.0)  # the measured 10 s, all at 15 m/s
    assert m['time_above_17_s'] == 0.0
    assert m['max_gust_mps'] == pytest.approx(speed)
    # The centre of mass hangs on the rope line, L + c/2 from the tip, blown downwind (+X) of the
    # tip at (0, rho): the working radius grows with the swing, and the load is T / g.
    rho = 1.25 + 8.0 * math.cos(math.radians(20.0))
    radius = math.hypot((3.0 + c / 2.0) * math.sin(theta), rho)
    rated = float(config.to_lift_params({}).chart.rated_load(radius))
    assert radius - rho > 0.01
    assert m['max_utilisation_radius_m'] == pytest.approx(radius, abs=1e-3)  # theta within 1 %: 0.3 mm
    assert m['max_utilisation_pct'] == pytest.approx(100.0 * math.hypot(mass * G, force(theta)) / G / rated, rel=0.01)


def test_trapezoidal_move_leaves_the_analytic_residual_swing() -> None:
    """A point mass under a level trapezoidal tip move swings after it with (4a/g)|sin(w Tr/2) sin(w (Tr+Tc)/2)|."""
    length, speed, accel = 3.0, 0.1, 0.2  # telescope at 0.1 m/s, 0.2 m/s^2: Tr = 0.5 s; luff 0: the tip moves level
    spec = spec_of(_doc(
        {'load.hook_offset': [0.0, 0.0, 0.0], 'load.size': [0.1, 0.1, 0.1], 'crane.initial.luff': 0.0,
         'rope.length': length},
        duration=16.0, cycle=[{'joint': 'telescope', 'start': 0.0, 'end': 10.0, 'speed': speed}],
        metrics={'sample_rate_hz': 100.0},
    ))
    m = simulate_run(spec, run_def(spec, 0))
    w = math.sqrt(G / length)
    ramp, cruise = speed / accel, 10.0 - 2.0 * speed / accel
    expected = 4.0 * accel / G * abs(math.sin(w * ramp / 2.0) * math.sin(w * (ramp + cruise) / 2.0))
    assert m['residual_swing_rad'] == pytest.approx(expected, rel=0.005)


def test_a_failing_run_is_a_result_with_the_reason() -> None:
    """A run whose parameters the core refuses gives a failed result, not an exception."""
    spec = spec_of(_doc({'rope.length': {'uniform': [41.0, 42.0]}}))
    result = execute_run(spec, run_def(spec, 0))
    assert result.status == 'failed' and result.metrics is None
    assert result.error.startswith('ParameterError: rope.length = 41.')
    assert 'outside the winch limits' in result.error


def test_wind_sources_add_up_with_the_gust_and_the_warm_up() -> None:
    """The mean wind, the gust's peak V + 0.74 V_gust at T/2 after its start, the smooth warm-up, the direction."""
    spec = spec_of(_doc({'wind.mean': 10.0, 'gust.amplitude': 4.0, 'gust.start': 2.0, 'wind.direction': 0.5 * math.pi},
                        warmup=4.0, duration=20.0))
    run = run_def(spec, 0)
    values = node_values(spec, run.values)
    times = np.array([0.0, 1.0, 4.0, 4.0 + 2.0 + 10.5 / 2.0, 20.0])
    wind = wind_series(spec, run, values, times, 4.0)
    assert_allclose(wind[:, 0], 0.0, atol=1e-12)  # towards +Y
    assert_allclose(wind[:, 1], [0.0, 10.0 * 0.5 * (1.0 - math.cos(math.pi / 4.0)), 10.0, 10.0 + 0.74 * 4.0, 10.0],
                    rtol=1e-12)


def test_recorded_wind_is_read_scaled_and_offset(tmp_path: Path) -> None:
    """wind.record: a CSV of time,speed, sampled from wind.record_start on, times wind.record_scale."""
    (tmp_path / 'wind.csv').write_text('time,speed\n0.0,5.0\n10.0,5.0\n10.5,15.0\n100.0,15.0\n', encoding='utf-8')
    spec = spec_of(_doc({'wind.record': 'wind.csv', 'wind.record_start': 20.0, 'wind.record_scale': 1.2}), tmp_path)
    m = simulate_run(spec, run_def(spec, 0))
    assert m['max_gust_mps'] == pytest.approx(18.0)
    assert m['time_above_17_s'] == pytest.approx(5.0)


def test_gust_at_the_boom_tip_through_the_profile() -> None:
    """A fixed anemometer at 10 m and the power law: the limits see the wind at the boom tip's height."""
    spec = spec_of(_doc({'wind.mean': 15.0, 'wind.profile': 'power_law', 'wind.anemometer_mount': 'fixed'}))
    m = simulate_run(spec, run_def(spec, 0))
    tip = 1.55 + 8.0 * math.sin(math.radians(20.0))
    assert m['max_gust_mps'] == pytest.approx(15.0 * (tip / 10.0) ** 0.14, rel=1e-9)


@pytest.mark.parametrize(('parameters', 'top'), [
    ({'wind.mean': 9.0, 'wind.turbulence': 'B', 'gust.amplitude': 5.0, 'gust.start': 3.0, 'rope.length': 5.0},
     {'cycle': 'paper', 'duration': 45.0, 'warmup': 5.0}),
    ({'wind.mean': 15.0, 'wind.profile': 'power_law', 'wind.anemometer_mount': 'fixed', 'cycle.speed_factor': 0.7},
     {'cycle': 'paper', 'duration': 42.0, 'metrics': {'sample_rate_hz': 33.0}}),
    ({'wind.mean': 6.0, 'commands.timeout': 0.0, 'rate_hz': 250.0}, {'cycle': 'paper', 'duration': 41.0}),
    ({'wind.mean': 3.0}, {'duration': 7.0}),
    ({'wind.mean': 12.0, 'stability.enabled': True}, {'cycle': 'paper', 'duration': 41.0}),
])
def test_blocks_give_the_metrics_of_the_plain_tick_by_tick_run(parameters: dict[str, Any], top: dict[str, Any],
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """The run's planned blocks and a plain loop of set_wind, command_velocity, advance and snapshot give the same
    metrics, exactly (docs/exactness.md): turbulence, tip wind, cycles."""
    from crane_wind_sim.sweep import simulate as module

    spec = spec_of(_doc(parameters, runs=2, **top))
    for number in range(2):
        run = run_def(spec, number)
        fast = simulate_run(spec, run)
        with monkeypatch.context() as m:
            m.setattr(module, '_look', look_tick_by_tick)
            slow = simulate_run(spec, run)
        assert fast.keys() == slow.keys()
        for key in fast:
            assert fast[key] == slow[key] or (math.isnan(fast[key]) and math.isnan(slow[key])), key


def test_absurd_wind_fails_the_batched_run_as_the_tick_by_tick_one() -> None:
    """A gust past the absurd-wind limit: the same failure text from both loops."""
    spec = spec_of(_doc({'wind.mean': 100.0, 'gust.amplitude': 80.0, 'gust.start': 1.0}, duration=20.0))
    results = []
    from crane_wind_sim.sweep import simulate as module

    for look in (module._look, look_tick_by_tick):
        with pytest.raises(Exception) as info, pytest.MonkeyPatch.context() as m:
            m.setattr(module, '_look', look)
            simulate_run(spec, run_def(spec, 0))
        results.append((type(info.value), str(info.value)))
    assert results[0] == results[1]
    assert 'absurd' in results[0][1]
