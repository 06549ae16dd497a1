"""An error-controlled Dormand-Prince 5(4) integrator (the method of MATLAB's ode45).

The fixed-rate simulation calls it once per piece of a tick (see actuator.split_tick): the
inputs are smooth inside a piece, so the method keeps its order and its error estimate.
make_integrator() builds it for a right-hand side f(t, y, args); for a numba-compiled f the
integrator is compiled too, so a whole piece runs in machine code.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import numpy as np

from ..errors import DivergenceError, IntegrationError
from .jit import is_compiled, jit

# Butcher tableau of Dormand & Prince (1980), 5th-order solution with 4th-order embedded.
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
E1, E3, E4, E5, E6, E7 = 71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 5.0

OK, NON_FINITE, BUDGET, UNDERFLOW = 0, 1, 2, 3
"""Status codes of a raw integrator."""

Rhs = Callable[[float, np.ndarray], np.ndarray]


class StepStats(NamedTuple):
    """What one call of integrate did."""

    accepted: int
    rejected: int
    evaluations: int
    next_step: float
    """Step size the error control proposes for what follows, s."""


class Integrator(Protocol):
    """What integrates y' = f(t, y) over one piece of a tick (integrate's signature)."""

    def __call__(  # noqa: D102 - the class's docstring
        self,
        f: Rhs,
        t0: float,
        y0: np.ndarray,
        t1: float,
        *,
        rtol: float,
        atol: float,
        first_step: float | None = None,
        max_steps: int = 10000,
    ) -> tuple[np.ndarray, StepStats]: ...


@jit
def _rms(err: np.ndarray, y: np.ndarray, y_new: np.ndarray, rtol: float, atol: float) -> float:
    total = 0.0
    for i in range(err.size):
        scale = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        total += (err[i] / scale) ** 2
    return math.sqrt(total / err.size)


def make_integrator(f: Callable[..., np.ndarray]) -> Callable[..., tuple[Any, ...]]:
    """Return a DOPRI5 integrator for y' = f(t, y, args), compiled if f is.

    The integrator is called as integ(t0, y0, t1, args, h0, rtol, atol, max_steps), h0 <= 0
    asking for an estimated first step, and returns (y1, accepted, rejected, evaluations,
    next_step, status, t, h, error_ratio) with status OK, NON_FINITE, BUDGET or UNDERFLOW (then
    y1 is the last accepted state and t, h, error_ratio say where it stopped).
    """

    def integ(
        t0: float, y0: np.ndarray, t1: float, args: Any, h0: float, rtol: float, atol: float,
        max_steps: int,
    ) -> tuple[Any, ...]:
        y = y0
        t = t0
        k1 = f(t, y, args)
        evals = 1
        h = h0
        if h <= 0.0:
            # Hairer, Norsett & Wanner, Solving ODEs I, II.4: a step whose Euler term is small.
            d0 = _rms(y, y, y, rtol, atol)
            d1 = _rms(k1, y, y, rtol, atol)
            h = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
            k0 = f(t + h, y + h * k1, args)
            evals += 1
            d2 = _rms(k0 - k1, y, y, rtol, atol) / h
            h1 = max(1e-6, h * 1e-3) if max(d1, d2) <= 1e-15 else (0.01 / max(d1, d2)) ** 0.2
            h = min(100.0 * h, h1)
        accepted = 0
        rejected = 0
        err = 0.0
        while True:
            remaining = t1 - t
            proposed = h
            last = h >= remaining * (1.0 - 1e-12)
            if last:
                h = remaining
            k2 = f(t + C2 * h, y + h * (A21 * k1), args)
            k3 = f(t + C3 * h, y + h * (A31 * k1 + A32 * k2), args)
            k4 = f(t + C4 * h, y + h * (A41 * k1 + A42 * k2 + A43 * k3), args)
            k5 = f(t + C5 * h, y + h * (A51 * k1 + A52 * k2 + A53 * k3 + A54 * k4), args)
            k6 = f(t + h, y + h * (A61 * k1 + A62 * k2 + A63 * k3 + A64 * k4 + A65 * k5), args)
            y_new = y + h * (B1 * k1 + B3 * k3 + B4 * k4 + B5 * k5 + B6 * k6)
            k7 = f(t + h, y_new, args)
            evals += 6
            err = _rms(h * (E1 * k1 + E3 * k3 + E4 * k4 + E5 * k5 + E6 * k6 + E7 * k7), y, y_new, rtol, atol)
            if not math.isfinite(err):
                return y, accepted, rejected, evals, h, NON_FINITE, t + h, h, err
            if err <= 1.0:
                accepted += 1
                factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** -0.2)
                t = t1 if last else t + h
                y = y_new
                k1 = k7
                h_next = h * factor
                if last:
                    # A last step clipped to land on t1 says little about the step to come.
                    if h < proposed:
                        h_next = max(h_next, proposed)
                    return y, accepted, rejected, evals, h_next, OK, t, h, err
                h = h_next
            else:
                rejected += 1
                h *= max(MIN_FACTOR, SAFETY * err ** -0.2)
            if accepted + rejected >= max_steps:
                return y, accepted, rejected, evals, h, BUDGET, t, h, err
            if h < 1e-14 * max(1.0, abs(t)):
                return y, accepted, rejected, evals, h, UNDERFLOW, t, h, err

    if is_compiled(f):
        return jit(integ)
    return integ


def check(status: int, t: float, h: float, err: float, max_steps: int) -> None:
    """Raise the IntegrationError that a raw integrator's status stands for.

    Raises:
        DivergenceError: The state became non-finite.
        IntegrationError: The step budget ran out or the step size underflowed.
    """
    if status == NON_FINITE:
        msg = f'non-finite state at t = {t:.9g} s (step {h:.3g} s)'
        raise DivergenceError(msg)
    if status == BUDGET:
        msg = f'step budget of {max_steps} exhausted at t = {t:.9g} s (step {h:.3g} s, error ratio {err:.3g})'
    elif status == UNDERFLOW:
        msg = f'step size underflow ({h:.3g} s) at t = {t:.9g} s'
    else:
        return
    raise IntegrationError(msg)


def integrate(
    f: Rhs,
    t0: float,
    y0: np.ndarray,
    t1: float,
    *,
    rtol: float,
    atol: float,
    first_step: float | None = None,
    max_steps: int = 10000,
) -> tuple[np.ndarray, StepStats]:
    """Integrate y' = f(t, y) from t0 to t1 exactly (the last step lands on t1).

    Args:
        f: Right-hand side, smooth on [t0, t1].
        t0: Start time, s.
        y0: Start state.
        t1: End time, s (> t0).
        rtol: Relative tolerance per step.
        atol: Absolute tolerance per step.
        first_step: Step to try first (the previous call's next_step); estimated if None.
        max_steps: Budget of accepted plus rejected steps.

    Returns:
        (state at t1, statistics).

    Raises:
        IntegrationError: The budget ran out, the step size underflowed or the state
            became non-finite.
    """
    integ = make_integrator(lambda t, y, _: f(t, y))
    h0 = first_step if first_step is not None else 0.0
    y, acc, rej, evals, h_next, status, t, h, err = integ(
        t0, np.asarray(y0, dtype=float), t1, None, h0, rtol, atol, max_steps
    )
    check(status, t, h, err, max_steps)
    return y, StepStats(acc, rej, evals, h_next)
