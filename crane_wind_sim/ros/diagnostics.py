"""What the node reports on /diagnostics, as plain records (no ROS): built here, sent by the node.

One status per concern: the integrator, each wind input, the commands, the rope, the
3-second gust at the boom tip against the crane wind limits (core.safety: the paper's 10 / 17 /
20 m/s and, for the lift, EN 13000's permissible speed), the load-moment indicator (the rope's
load against the load chart at the working radius, with those wind limits beside it) and, with
stability.enabled, the outrigger reactions and the tipping margin (core/stability.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

from ..core import JOINT_NAMES, Snapshot, safety
from ..core.safety import Assessment, LiftParams


class Level(IntEnum):
    """A status level, with the values of diagnostic_msgs/DiagnosticStatus."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


class Status(NamedTuple):
    """One diagnostic status."""

    level: Level
    name: str
    message: str
    values: tuple[tuple[str, str], ...] = ()


class Counts(NamedTuple):
    """What one input topic received, and what was wrong with it."""

    topic: str
    received: int
    bad: int
    clamped: int
    dropped: int
    """Discarded unread because the input queue was full."""
    recent_bad: int
    """Bad messages since the last report."""
    recent_clamped: int
    last_error: str
    last_warning: str


@dataclass
class TopicCounter:
    """Counts of one input topic, with a mark at the last report."""

    topic: str
    received: int = 0
    bad: int = 0
    clamped: int = 0
    dropped: int = 0
    last_error: str = ''
    last_warning: str = ''
    _bad_mark: int = 0
    _clamped_mark: int = 0

    def fail(self, text: str) -> None:
        """Count a bad message."""
        self.bad += 1
        self.last_error = text

    def clamp(self, text: str) -> None:
        """Count a command clamped to the limits."""
        self.clamped += 1
        self.last_warning = text

    def counts(self) -> Counts:
        """Return the counts."""
        return Counts(
            self.topic, self.received, self.bad, self.clamped, self.dropped,
            self.bad - self._bad_mark, self.clamped - self._clamped_mark,
            self.last_error, self.last_warning,
        )

    def mark(self) -> None:
        """Start a new report period."""
        self._bad_mark = self.bad
        self._clamped_mark = self.clamped


class Throttle:
    """Let one event per key through per period; count the ones held back."""

    def __init__(self, period_ns: int) -> None:
        """Throttle to one event per key every period_ns."""
        self._period_ns = period_ns
        self._last: dict[str, int] = {}
        self._held: dict[str, int] = {}

    def ready(self, key: str, now_ns: int) -> int | None:
        """Return how many events of key were held back if this one may pass, else None."""
        last = self._last.get(key)
        if last is not None and now_ns - last < self._period_ns:
            self._held[key] = self._held.get(key, 0) + 1
            return None
        self._last[key] = now_ns
        return self._held.pop(key, 0)


class IntegratorReport(NamedTuple):
    """How the loop and the integrator are doing."""

    mode: str
    """'real time', 'as fast as possible', 'lockstep' or 'paused'."""
    requested_rtf: float
    """real_time_factor (0 = as fast as possible)."""
    achieved_rtf: float | None
    """Sim time over steady time since the last report, None if not measured."""
    ticks: int
    sim_time: float
    """s."""
    overruns: int
    """Ticks given up because the loop could not catch up (sim time fell behind), since start."""
    recent_overruns: int
    tick_time_mean: float | None
    """Steady time one tick took, mean since the last report, s."""
    tick_time_max: float | None
    period_error_p50: float | None
    """|interval between tick starts - period|, median over the recent ticks, s."""
    period_error_p99: float | None
    """The same, 99th percentile, s."""
    lateness_p50: float | None
    """Tick start after its scheduled time, median over the recent ticks, s."""
    lateness_p99: float | None
    """The same, 99th percentile, s."""
    late_ticks: int
    """Ticks started more than a period late (and caught up), since start."""
    evaluations: int
    """Right-hand-side evaluations of the last tick."""
    rejected: int
    """Rejected steps of the last tick."""
    constraint_error: float | None
    """|d| - chi of the last good state, m."""
    failed_ticks: int
    error: str
    """The last tick's IntegrationError or non-finite output, '' if it succeeded."""
    input_wait_p50: float | None = None
    """Steady time from an input's arrival to the start of the tick that applied it, median over
    the recent inputs, s (real time only)."""
    input_wait_p99: float | None = None
    """The same, 99th percentile, s."""


class WindReport(NamedTuple):
    """One wind source."""

    name: str
    counts: tuple[Counts, ...]
    """One per topic of the source."""
    height: float | None
    """Mounting height, m (None: the reference height)."""
    age: float | None
    """s since the last good reading, None if none."""
    stale: bool
    speed: float | None
    """Speed of the last good reading at the reference height, m/s."""
    optional: bool = False
    """Silence is not a fault (the default input while further anemometers are in use)."""


class CommandReport(NamedTuple):
    """The joint commands."""

    counts: tuple[Counts, ...]
    modes: tuple[str, ...]
    """Per joint: 'velocity', 'position' or 'hold'."""
    stale: tuple[bool, ...]
    """Per joint: a velocity command timed out (dead man: falls to zero)."""


def _f(value: float | None, fmt: str = '.6g') -> str:
    return 'n/a' if value is None else format(value, fmt)


def _ms(seconds: float | None) -> str:
    return _f(None if seconds is None else seconds * 1e3, '.4g')


def integrator_status(prefix: str, r: IntegratorReport) -> Status:
    """Return the integrator's status: ERROR on a failed tick, WARN on overruns or a slow loop."""
    values = (
        ('mode', r.mode),
        ('real_time_factor requested', 'max' if r.requested_rtf == 0.0 else _f(r.requested_rtf)),
        ('real_time_factor achieved', _f(r.achieved_rtf, '.4g')),
        ('ticks', str(r.ticks)),
        ('sim time (s)', format(r.sim_time, '.9g')),
        ('overruns', str(r.overruns)),
        ('overruns since last report', str(r.recent_overruns)),
        ('tick time mean (ms)', _ms(r.tick_time_mean)),
        ('tick time max (ms)', _ms(r.tick_time_max)),
        ('period error p50 (ms)', _ms(r.period_error_p50)),
        ('period error p99 (ms)', _ms(r.period_error_p99)),
        ('tick lateness p50 (ms)', _ms(r.lateness_p50)),
        ('tick lateness p99 (ms)', _ms(r.lateness_p99)),
        ('late ticks (caught up)', str(r.late_ticks)),
        ('input wait p50 (ms)', _ms(r.input_wait_p50)),
        ('input wait p99 (ms)', _ms(r.input_wait_p99)),
        ('evaluations last tick', str(r.evaluations)),
        ('rejected steps last tick', str(r.rejected)),
        ('constraint error (m)', _f(r.constraint_error, '.3e')),
        ('failed ticks', str(r.failed_ticks)),
    )
    name = f'{prefix}: integrator'
    if r.error:
        return Status(Level.ERROR, name, f'{r.error}; holding the last good state', values)
    if r.recent_overruns:
        return Status(Level.WARN, name, f'{r.recent_overruns} overruns since the last report', values)
    if (
        r.mode == 'real time' and r.achieved_rtf is not None
        and r.achieved_rtf < 0.9 * r.requested_rtf
    ):
        text = f'slower than asked: real-time factor {r.achieved_rtf:.3g} of {r.requested_rtf:g}'
        return Status(Level.WARN, name, text, values)
    return Status(Level.OK, name, r.mode, values)


def _count_values(c: Counts) -> tuple[tuple[str, str], ...]:
    return (
        (f'{c.topic} received', str(c.received)),
        (f'{c.topic} bad', str(c.bad)),
        (f'{c.topic} clamped', str(c.clamped)),
        (f'{c.topic} dropped', str(c.dropped)),
        (f'{c.topic} last error', c.last_error),
        (f'{c.topic} last warning', c.last_warning),
    )


def _problems(counts: Sequence[Counts]) -> list[str]:
    out = []
    for c in counts:
        if c.recent_bad:
            out.append(f'{c.recent_bad} bad on {c.topic} (last: {c.last_error})')
        if c.recent_clamped:
            out.append(f'{c.recent_clamped} clamped on {c.topic} (last: {c.last_warning})')
    return out


def wind_status(prefix: str, w: WindReport) -> Status:
    """Return a wind source's status: STALE if silent too long, WARN on bad messages, else OK."""
    values: tuple[tuple[str, str], ...] = (
        ('height (m)', 'reference' if w.height is None else _f(w.height)),
        ('age (s)', _f(w.age, '.3f')),
        ('speed (m/s)', _f(w.speed, '.4g')),
        ('stale', str(w.stale).lower()),
    )
    for c in w.counts:
        values += _count_values(c)
    name = f'{prefix}: wind input {w.name}'
    problems = _problems(w.counts)
    if w.stale and not (w.optional and w.age is None):
        state = 'STALE: no message yet' if w.age is None else f'STALE: last message {w.age:.3g} s ago'
        return Status(Level.STALE, name, '; '.join([state, *problems]), values)
    if problems:
        return Status(Level.WARN, name, '; '.join(problems), values)
    if w.age is None:
        return Status(Level.OK, name, 'no message (further anemometers in use)', values)
    return Status(Level.OK, name, f'OK, {w.speed:.3g} m/s', values)


def command_status(prefix: str, c: CommandReport) -> Status:
    """Return the commands' status: WARN on bad or clamped commands since the last report."""
    values: tuple[tuple[str, str], ...] = tuple(
        (f'{j} mode', f'{m} (timed out, zero)' if s else m)
        for j, m, s in zip(JOINT_NAMES, c.modes, c.stale)
    )
    for k in c.counts:
        values += _count_values(k)
    name = f'{prefix}: commands'
    problems = _problems(c.counts)
    if problems:
        return Status(Level.WARN, name, '; '.join(problems), values)
    timed_out = [j for j, s in zip(JOINT_NAMES, c.stale) if s]
    if timed_out:
        return Status(Level.OK, name, f'velocity timed out, zero: {", ".join(timed_out)}', values)
    return Status(Level.OK, name, 'OK', values)


def rope_status(prefix: str, snap: Snapshot | None) -> Status:
    """Return the rope's status: WARN if slack."""
    name = f'{prefix}: rope'
    if snap is None:
        return Status(Level.STALE, name, 'no state yet')
    values = (
        ('tension (N)', f'{snap.tension:.6g}'),
        ('constraint error (m)', f'{snap.constraint_error:.3e}'),
        ('slack', str(snap.slack).lower()),
    )
    if snap.slack:
        return Status(Level.WARN, name, f'rope slack (tension {snap.tension:.4g} N)', values)
    return Status(Level.OK, name, f'taut, tension {snap.tension:.4g} N', values)


def wind_limit_status(
    prefix: str, assessment: Assessment | None, *, fresh: bool, at_load: float | None
) -> Status:
    """Return the 3-second gust at the boom tip against the limits (STALE without a fresh reading)."""
    name = f'{prefix}: wind limits'
    if assessment is None:
        return Status(Level.STALE, name, 'no wind measurement yet', (('speed at the load (m/s)', _f(at_load, '.4g')),))
    a = assessment
    values = (
        ('3 s gust at the boom tip (m/s)', f'{a.speed:.4g}'),
        ('band', a.band.action),
        ('EN 13000 permissible (m/s)', _f(a.permissible, '.4g')),
        ('stop limit (m/s)', f'{a.limit:.4g}'),
        ('margin (m/s)', f'{a.margin:.4g}'),
        ('speed at the load (m/s)', _f(at_load, '.4g')),
    )
    if not fresh:
        return Status(Level.STALE, name, f'no fresh wind measurement (last: {a.message})', values)
    return Status(Level(int(a.level)), name, a.message, values)


def load_moment_status(
    prefix: str, snap: Snapshot | None, lift: LiftParams, assessment: Assessment | None
) -> Status:
    """Return the load on the rope against the load chart: WARN above 90 %, ERROR above 100 %.

    STALE before the first state; OK without a load chart. The wind limits are values beside it:
    the paper's 10 / 17 / 20 m/s (above 17 m/s the paper halves the load: the utilisation against
    half the chart is given then), EN 13000's permissible speed for the lift, and the 3 s gust.
    """
    name = f'{prefix}: load moment'
    gust = None if assessment is None else assessment.speed
    wind_values: tuple[tuple[str, str], ...] = (
        ('3 s gust at the boom tip (m/s)', _f(gust, '.4g')),
        ('paper wind band', 'n/a' if assessment is None else assessment.band.action),
        ('paper wind limits (m/s)', (f'{safety.NORMAL_LIMIT:g} restricted, {safety.ANCHOR_LIMIT:g} anchor and halve '
                                     f'the load, {safety.STOP_LIMIT:g} stop')),
        ('EN 13000 permissible wind (m/s)', f'{lift.permissible_wind_speed:.4g}'),
    )
    if lift.chart is None:
        return Status(Level.OK, name, 'no load chart (safety.load_chart empty)', wind_values)
    if snap is None:
        return Status(Level.STALE, name, 'no state yet', wind_values)
    lm = safety.load_moment(snap.position, snap.tension, lift.chart, gravity=lift.gravity)
    halved = 'n/a (gust not above 17 m/s)'
    if gust is not None and gust > safety.ANCHOR_LIMIT:
        halved = _f(float(safety.utilisation(lm.dynamic_load, 0.5 * lm.rated_load)), '.4g')
    values = (
        ('utilisation (%)', _f(lm.utilisation, '.4g')),
        ('working radius (m)', f'{lm.radius:.4g}'),
        ('dynamic load (kg)', f'{lm.dynamic_load:.5g}'),
        ('rated load (kg)', f'{lm.rated_load:.5g}'),
        ('load moment (t m)', f'{lm.moment / (lift.gravity * safety.TONNE):.4g}'),
        ('chart radii (m)', f'{lift.chart.radii[0]:g} to {lift.chart.radii[-1]:g}'),
        ('utilisation against half the chart (%)', halved),
        *wind_values,
    )
    return Status(Level(int(lm.level)), name, lm.message, values)


class StabilityReport(NamedTuple):
    """The outrigger reactions and the tipping margin of the last good tick, with their limits."""

    reactions: tuple[float, ...]
    """N, in pad order (0: lifted off)."""
    margin: float
    """Stabilising over overturning moment about the critical tipping line."""
    margin_limit: float
    """stability.margin_limit."""
    warn_fraction: float
    """stability.warn_fraction: a reaction under it times the mean one is near lift-off."""


def stability_status(prefix: str, r: StabilityReport | None) -> Status:
    """Return the outriggers' status: ERROR when a pad lifts or the margin is under its limit, WARN near lift-off."""
    name = f'{prefix}: outriggers'
    if r is None or not all(math.isfinite(x) for x in (*r.reactions, r.margin)):
        return Status(Level.STALE, name, 'no state yet')
    mean = sum(r.reactions) / len(r.reactions)
    least = min(range(len(r.reactions)), key=lambda i: r.reactions[i])
    values = (
        *((f'pad {i} reaction (N)', f'{x:.6g}') for i, x in enumerate(r.reactions)),
        ('tipping margin', f'{r.margin:.4g}'),
        ('margin limit', f'{r.margin_limit:.4g}'),
    )
    lifted = [i for i, x in enumerate(r.reactions) if x <= 0.0]
    if r.margin < r.margin_limit:
        return Status(Level.ERROR, name, f'tipping margin {r.margin:.3g} under the limit {r.margin_limit:.3g}', values)
    if lifted:
        return Status(Level.ERROR, name, f'pad {", ".join(map(str, lifted))} lifted off', values)
    if r.reactions[least] < r.warn_fraction * mean:
        return Status(Level.WARN, name, f'pad {least} near lift-off ({r.reactions[least]:.4g} N)', values)
    return Status(Level.OK, name, f'all pads down, tipping margin {r.margin:.3g}', values)


def statuses(
    prefix: str,
    *,
    integrator: IntegratorReport,
    winds: Sequence[WindReport],
    commands: CommandReport,
    snapshot: Snapshot | None,
    assessment: Assessment | None,
    wind_fresh: bool,
    lift: LiftParams | None = None,
    stability: StabilityReport | None = None,
    outriggers: bool = False,
) -> list[Status]:
    """Return every status of the node, in a fixed order.

    Args:
        prefix: Start of every status name (the node's name).
        integrator: The loop and the integrator.
        winds: Each wind source.
        commands: The joint commands.
        snapshot: The last good state, None if none yet.
        assessment: The 3-second gust at the boom tip against the limits, None before any wind.
        wind_fresh: Whether any wind source is fresh.
        lift: The lift, for the load-moment indicator (None: no load-moment status).
        stability: The outriggers of the last good tick (None: none yet).
        outriggers: Whether to report the outriggers (stability.enabled).

    Returns:
        The statuses.
    """
    at_load = None if snapshot is None else math.sqrt(sum(v * v for v in snapshot.wind))
    return [
        integrator_status(prefix, integrator),
        *(wind_status(prefix, w) for w in winds),
        command_status(prefix, commands),
        rope_status(prefix, snapshot),
        wind_limit_status(prefix, assessment, fresh=wind_fresh, at_load=at_load),
        *(() if lift is None else (load_moment_status(prefix, snapshot, lift, assessment),)),
        *((stability_status(prefix, stability),) if outriggers else ()),
    ]
