"""Tests of the rope angles and their derivatives (core/swing.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim.core.swing import rope_angles, rope_direction
from crane_wind_sim.sweep.metrics import rope_angles as metric_angles


@pytest.mark.parametrize(('tx', 'ty'), [(0.0, 0.0), (0.3, -0.2), (-1.2, 2.5), (0.7, -3.0)])
def test_angles_invert_the_rope_direction(tx: float, ty: float) -> None:
    """rope_angles of L u(tx, ty) gives tx, ty back, as the sweep's metric counts them too."""
    u, _, _ = rope_direction(tx, ty)
    assert math.hypot(*u) == pytest.approx(1.0, abs=1e-15)
    got = rope_angles(tuple(2.5 * c for c in u), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert got[:2] == pytest.approx((tx, ty), abs=1e-14)
    _, mx, my = metric_angles(np.array([u]))
    assert (mx[0], my[0]) == pytest.approx((tx, ty), abs=1e-14)


def test_direction_derivatives_are_the_partials() -> None:
    """du/dtheta_x and du/dtheta_y of rope_direction are its partial derivatives (central differences, 1e-9)."""
    tx, ty, h = 0.4, -0.7, 1e-6
    _, du_x, du_y = rope_direction(tx, ty)
    num_x = (np.array(rope_direction(tx + h, ty)[0]) - rope_direction(tx - h, ty)[0]) / (2 * h)
    num_y = (np.array(rope_direction(tx, ty + h)[0]) - rope_direction(tx, ty - h)[0]) / (2 * h)
    np.testing.assert_allclose(du_x, num_x, atol=1e-9)
    np.testing.assert_allclose(du_y, num_y, atol=1e-9)


def test_rates_and_accelerations_of_a_known_motion() -> None:
    """For d(t) = L(t) u(tx(t), ty(t)) with known tx, ty, the rates and accelerations are recovered (1e-6)."""
    def angles(t: float) -> tuple[float, float]:
        return 0.3 * math.sin(1.3 * t), -0.2 + 0.4 * math.cos(0.9 * t)

    def d(t: float) -> np.ndarray:
        tx, ty = angles(t)
        return (3.0 + 0.5 * math.sin(2.0 * t)) * np.array(rope_direction(tx, ty)[0])

    h = 1e-4
    for t in (0.0, 0.7, 2.1, 4.4):
        dd = (d(t + h) - d(t - h)) / (2 * h)
        ddd = (d(t + h) - 2 * d(t) + d(t - h)) / h**2
        got = rope_angles(tuple(d(t)), tuple(dd), tuple(ddd))
        tx_d, ty_d = 0.3 * 1.3 * math.cos(1.3 * t), -0.4 * 0.9 * math.sin(0.9 * t)
        tx_dd, ty_dd = -0.3 * 1.3**2 * math.sin(1.3 * t), -0.4 * 0.9**2 * math.cos(0.9 * t)
        # Central differences of step 1e-4 are good to ~1e-8 in the rates and ~1e-6 in the accelerations.
        assert got[:2] == pytest.approx(angles(t), abs=1e-14)
        assert got[2:4] == pytest.approx((tx_d, ty_d), abs=1e-7)
        assert got[4:6] == pytest.approx((tx_dd, ty_dd), abs=2e-6)
