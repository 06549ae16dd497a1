"""When the ticks of the real-time loop are due, on the steady clock (no ROS; times in ns).

Tick n is due at t0 + n * period, t0 the time of the first call. Each timer call takes every tick
due by now (a call up to half a period early still takes its tick, so the timer's own phase does
not matter), at most `catch_up` of them, or as many as fill `catch_up_ns` if more: a short stall
(of the process, or of a virtual machine's CPU) is made up and costs no sim time. Ticks
still due beyond that are given up and counted as overruns: sim time falls behind wall time.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence


def percentiles(values: Sequence[float]) -> tuple[float, float]:
    """Return the median and the 99th percentile of values (not empty)."""
    ordered = sorted(values)
    return ordered[len(ordered) // 2], ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]


class Schedule:
    """The tick schedule of a loop at a fixed period, with its timing figures."""

    def __init__(self, period_ns: float, *, catch_up: int = 10, catch_up_ns: float = 0.0, kept: int = 1000) -> None:
        """Schedule ticks every period_ns; keep the figures of the last kept calls and ticks."""
        self.period_ns = float(period_ns)
        self.catch_up = catch_up
        self.catch_up_ns = float(catch_up_ns)
        self.overruns = 0
        """Ticks given up, since start."""
        self.late = 0
        """Ticks taken more than a period after they were due (made up), since start."""
        self.intervals: deque[int] = deque(maxlen=kept)
        """Steady time between consecutive calls, ns."""
        self.lateness: deque[float] = deque(maxlen=kept)
        """How long after it was due each tick was taken, ns."""
        self._next: float | None = None
        self._last_call: int | None = None

    def restart(self, period_ns: float | None = None) -> None:
        """Start again at the next call (after a pause, or with a new period)."""
        if period_ns is not None:
            self.period_ns = float(period_ns)
        self._next = None
        self._last_call = None

    def take(self, now_ns: int) -> int:
        """Return how many ticks to run now, at steady time now_ns."""
        period = self.period_ns
        if self._last_call is not None:
            self.intervals.append(now_ns - self._last_call)
        self._last_call = now_ns
        if self._next is None:
            self._next = float(now_ns)
        n = 0
        most = max(self.catch_up, int(self.catch_up_ns // period)) if period > 0.0 else self.catch_up
        while self._next <= now_ns + 0.5 * period and n < most:
            lateness = max(0.0, now_ns - self._next)
            self.lateness.append(lateness)
            if lateness > period:
                self.late += 1
            self._next += period
            n += 1
        if self._next <= now_ns - 0.5 * period:
            missed = int((now_ns - self._next) // period) + 1
            self.overruns += missed
            self._next += missed * period
        return n

    @property
    def due_ns(self) -> float | None:
        """Return the steady time the next tick is due, ns; None before the first call."""
        return self._next

    def period_error(self) -> tuple[float, float] | None:
        """Return p50 and p99 of |interval between calls - period|, ns, None before two calls."""
        intervals = list(self.intervals)  # one copy: the loop's thread may append meanwhile
        if not intervals:
            return None
        return percentiles([abs(i - self.period_ns) for i in intervals])

    def lateness_percentiles(self) -> tuple[float, float] | None:
        """Return p50 and p99 of the ticks' lateness, ns, None before any tick."""
        lateness = list(self.lateness)
        if not lateness:
            return None
        return percentiles(lateness)
