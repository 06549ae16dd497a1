"""Tests of the Dormand-Prince 5(4) integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_wind_sim.core.stepper import integrate
from crane_wind_sim.errors import IntegrationError


def _oscillator(t: float, y: np.ndarray) -> np.ndarray:
    return np.array([y[1], -y[0]])


@pytest.mark.parametrize('rtol', [1e-4, 1e-7, 1e-10])
def test_error_follows_tolerance(rtol: float) -> None:
    """The harmonic oscillator over 10 rad lands within a small multiple of the tolerance."""
    y, stats = integrate(_oscillator, 0.0, np.array([1.0, 0.0]), 10.0, rtol=rtol, atol=rtol * 1e-2)
    err = np.max(np.abs(y - [math.cos(10.0), -math.sin(10.0)]))
    assert err < 50 * rtol
    assert stats.accepted > 0


def test_fifth_order_convergence() -> None:
    """Halving a fixed step (tolerance never binding) cuts the error by about 2^5."""
    errs = []
    for n in (20, 40):
        y = np.array([1.0, 0.0])
        for _ in range(n):
            y, _ = integrate(_oscillator, 0.0, y, 2.0 / n, rtol=1.0, atol=1.0, first_step=2.0 / n)
        errs.append(np.max(np.abs(y - [math.cos(2.0), -math.sin(2.0)])))
    assert 24 < errs[0] / errs[1] < 40


def test_lands_exactly_on_end() -> None:
    """The last step lands on t1: y' = 1 from 0 gives y(t1) = t1."""
    y, _ = integrate(lambda t, y: np.ones(1), 0.0, np.zeros(1), 0.3, rtol=1e-6, atol=1e-9)
    assert y[0] == pytest.approx(0.3, abs=1e-15)


def test_blow_up_is_reported() -> None:
    """A solution that blows up (y' = y^2 from 1, singular at t = 1) raises IntegrationError."""
    with pytest.raises(IntegrationError, match=r'(non-finite|underflow|budget)'):
        integrate(lambda t, y: y * y, 0.0, np.ones(1), 2.0, rtol=1e-8, atol=1e-10, max_steps=500)
