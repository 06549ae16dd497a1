"""Anti-sway input shaping: ZV and ZVD shapers tuned to the load's swing frequency, or to two modes.

A shaper convolves the operator's command with a few impulses whose residual swings cancel
(Singer & Seering 1990): for an undamped pendulum of frequency w, ZV is two halves half a period
apart, ZVD three impulses 1/4, 1/2, 1/4 at 0, T/2, T. With damping ratio zeta the amplitudes are
weighted by K = exp(-zeta pi / sqrt(1 - zeta^2)). A hook block (hook.mass > 0) makes the load a
double pendulum with two modes: a shaper for one leaves the other's swing; two_mode_impulses
convolves a shaper for each, and residual_vibration tells what a shaper leaves at a frequency.
"""

from __future__ import annotations

import math
from collections import deque

G = 9.81


def swing_frequency(rope_length: float, hook_to_com: float = 0.0, gyration_sq: float = 0.0,
                    gravity: float = G) -> float:
    """Return the slow swing mode's angular frequency, rad/s.

    A point mass on a rope of length L swings at sqrt(g/L). A body hung at h above its centre of
    mass, with k^2 = I/m about the swing axis, has the slow root of
    L k^2 w^4 - g (h^2 + k^2 + L h) w^2 + g^2 h = 0 (physics.md).
    """
    if hook_to_com <= 0.0 or gyration_sq <= 0.0:
        return math.sqrt(gravity / (rope_length + max(hook_to_com, 0.0)))
    a = rope_length * gyration_sq
    b = -gravity * (hook_to_com**2 + gyration_sq + rope_length * hook_to_com)
    c = gravity**2 * hook_to_com
    disc = math.sqrt(b * b - 4 * a * c)
    return math.sqrt((-b - disc) / (2 * a))


def _k(zeta: float) -> float:
    return math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))


def zv_impulses(omega: float, zeta: float = 0.0) -> list[tuple[float, float]]:
    """Return the ZV shaper's (time s, amplitude) impulses for frequency omega (rad/s)."""
    k = _k(zeta)
    half = math.pi / (omega * math.sqrt(1.0 - zeta * zeta))
    return [(0.0, 1.0 / (1.0 + k)), (half, k / (1.0 + k))]


def zvd_impulses(omega: float, zeta: float = 0.0) -> list[tuple[float, float]]:
    """Return the ZVD shaper's (time s, amplitude) impulses: robust to +-20 % frequency error."""
    k = _k(zeta)
    half = math.pi / (omega * math.sqrt(1.0 - zeta * zeta))
    s = 1.0 + 2.0 * k + k * k
    return [(0.0, 1.0 / s), (half, 2.0 * k / s), (2.0 * half, k * k / s)]


class InputShaper:
    """Shapes a command stream online: out(t) = sum_i A_i u(t - t_i), u held between samples."""

    def __init__(self, impulses: list[tuple[float, float]]) -> None:
        """Use these (time, amplitude) impulses; the amplitudes should sum to 1."""
        self.impulses = sorted(impulses)
        self._history: deque[tuple[float, float]] = deque()

    def update(self, t: float, command: float) -> float:
        """Record the command at time t (non-decreasing) and return the shaped command."""
        self._history.append((t, command))
        horizon = t - self.impulses[-1][0]
        # Keep the newest sample at or before the horizon: it is u(t - t_last).
        while len(self._history) > 1 and self._history[1][0] <= horizon + 1e-12:
            self._history.popleft()
        return sum(a * self._value(t - ti) for ti, a in self.impulses)

    def _value(self, t: float) -> float:
        value = 0.0
        for ts, u in self._history:
            if ts <= t + 1e-12:
                value = u
            else:
                break
        return value

    @property
    def duration(self) -> float:
        """Return how long the shaper delays the end of a move, s."""
        return self.impulses[-1][0]


def double_pendulum_frequencies(hook_mass: float, rope_length: float, load_mass: float, sling_length: float,
                                gravity: float = G) -> tuple[float, float]:
    """Return the two swing modes (slow, fast) of a hook block and a point load, rad/s.

    m1 the hook on the rope l1, m2 the load on the sling l2 (to its centre of mass):
    w^2 = g [(m1 + m2)(l1 + l2) -+ sqrt((m1 + m2)((m1 + m2)(l1 + l2)^2 - 4 m1 l1 l2))] / (2 m1 l1 l2).
    """
    m, length = hook_mass + load_mass, rope_length + sling_length
    root = math.sqrt(m * (m * length**2 - 4.0 * hook_mass * rope_length * sling_length))
    den = 2.0 * hook_mass * rope_length * sling_length
    return (math.sqrt(gravity * (m * length - root) / den), math.sqrt(gravity * (m * length + root) / den))


def convolve(first: list[tuple[float, float]], second: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Return the shaper of two in series (the product of their transforms).

    Every pair of impulses gives one at the sum of their times with the product of their amplitudes.
    """
    merged: dict[float, float] = {}
    for t1, a1 in first:
        for t2, a2 in second:
            t = round(t1 + t2, 12)
            merged[t] = merged.get(t, 0.0) + a1 * a2
    return sorted(merged.items())


def two_mode_impulses(omegas: tuple[float, float], kind: str = 'zvd', zeta: float = 0.0) -> list[tuple[float, float]]:
    """Return a shaper for two modes (a hook block's double pendulum): ZV or ZVD of each, convolved.

    It leaves no residual swing at either frequency; its duration is the sum of the two shapers'.
    """
    design = {'zv': zv_impulses, 'zvd': zvd_impulses}.get(kind)
    if design is None:
        msg = f"shaper kind must be 'zv' or 'zvd', got {kind!r}"
        raise ValueError(msg)
    return convolve(design(omegas[0], zeta), design(omegas[1], zeta))


def residual_vibration(impulses: list[tuple[float, float]], omega: float, zeta: float = 0.0) -> float:
    """Return the shaper's residual vibration at omega: its swing over that of an unshaped step, 0..1.

    Singer & Seering's V(omega, zeta) of the impulses (time, amplitude).
    """
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    end = impulses[-1][0]
    c = s = 0.0
    for t, a in impulses:
        e = a * math.exp(-zeta * omega * (end - t))
        c += e * math.cos(wd * t)
        s += e * math.sin(wd * t)
    return math.hypot(c, s)
