"""Tests of the per-run metrics on made-up samples: rope angles, residual swing, wind limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from crane_wind_sim.core.safety import LiftParams, LoadChart
from crane_wind_sim.sweep.metrics import chart_use, residual_swing, rope_angles, wind_limits

LIFT = LiftParams(mass=1200.0, projected_area=2.0, wind_coefficient=1.05, chart_wind_speed=9.0)


def test_rope_angles_follow_the_initial_rope_angles_convention() -> None:
    """A rope turned by theta_x about x, then theta_y about y (Simulation.reset) gives those angles back."""
    for tx, ty in [(0.0, 0.0), (0.3, 0.0), (0.0, -0.2), (0.25, 0.4)]:
        d = 3.0 * np.array([-math.sin(ty) * math.cos(tx), math.sin(tx), -math.cos(ty) * math.cos(tx)])
        deflection, ax, ay = rope_angles(d)
        assert_allclose([ax[0], ay[0]], [tx, ty], atol=1e-15)
        assert_allclose(deflection[0], math.acos(math.cos(tx) * math.cos(ty)), atol=1e-15)


def test_residual_swing_is_the_amplitude_of_planar_and_circular_swings() -> None:
    """About any mean: a planar swing gives its amplitude, and so does a circular one."""
    t = np.linspace(0.0, 10.0, 2001)
    planar = 0.12 + 0.05 * np.sin(2.0 * math.pi * 0.5 * t)
    assert residual_swing(np.zeros_like(t), planar) == pytest.approx(0.05, rel=1e-6)
    assert residual_swing(0.03 * np.cos(t * 3.0), 0.2 + 0.03 * np.sin(t * 3.0)) == pytest.approx(0.03, rel=1e-5)
    assert residual_swing(np.zeros(5), np.full(5, 0.3)) == 0.0
    assert math.isnan(residual_swing([], []))


def test_steady_wind_above_the_limits_for_the_measured_time() -> None:
    """A steady 18 m/s after calm is above 10 and 17 m/s, not 20, all the measured time but the gust's rise."""
    dt = 0.01
    t = np.arange(0.0, 30.0 + dt / 2, dt)
    speeds = np.where(t < 10.0, 0.0, 18.0)
    got = wind_limits(t, speeds, LIFT, start=10.0)
    assert got.max_gust == pytest.approx(18.0)
    # The 3-s gust ramps linearly from 0 to 18 over [10, 13]: above 10 m/s from 10 + 3 * 10/18.
    assert got.time_above['time_above_10_s'] == pytest.approx(20.0 - 3.0 * 10.0 / 18.0, abs=1e-9)
    assert got.time_above['time_above_17_s'] == pytest.approx(20.0 - 3.0 * 17.0 / 18.0, abs=1e-9)
    assert got.time_above['time_above_20_s'] == 0.0
    assert got.permissible == pytest.approx(LIFT.permissible_wind_speed)


def test_wind_before_the_window_counts_in_the_gust_not_in_the_time() -> None:
    """A gust in the warm-up is not counted, but the 3 s it leaves in the rolling mean are."""
    t = np.arange(0.0, 20.0 + 0.005, 0.01)
    speeds = np.where((t >= 5.0) & (t < 10.0), 25.0, 0.0)
    got = wind_limits(t, speeds, LIFT, start=10.0)
    assert got.max_gust == pytest.approx(25.0, abs=1e-9)  # the window starts where the mean is still 25
    assert got.time_above['time_above_20_s'] == pytest.approx(3.0 * (1.0 - 20.0 / 25.0), abs=1e-6)


def test_chart_use_is_the_largest_utilisation_and_its_radius() -> None:
    """The sample with the most tension for its radius wins, not the one with the most tension."""
    lift = LiftParams(mass=1200.0, projected_area=2.0, chart=LoadChart((2.0, 10.0), (5000.0, 1000.0)), gravity=10.0)
    # At 6 m the chart rates 3000 kg, at 8 m 2000 kg, at 3 m 4500 kg.
    positions = [(6.0, 0.0, 1.0), (0.0, -8.0, 2.0), (3.0 * math.cos(1.0), 3.0 * math.sin(1.0), 0.0)]
    tensions = [24_000.0, 18_000.0, 36_000.0]   # 80 %, 90 %, 80 %
    got = chart_use(positions, tensions, lift)
    assert got.utilisation == pytest.approx(90.0, rel=1e-12)
    assert got.radius == pytest.approx(8.0, rel=1e-15)
    none = chart_use(positions, tensions, LiftParams(mass=1200.0, projected_area=2.0))
    assert math.isnan(none.utilisation) and math.isnan(none.radius)
