"""The time bases: how validate places a bag's inputs (and reference samples) on the sim time axis.

One strategy per member of :class:`TimeBase`; what each means: docs/bags.md.
"""

from __future__ import annotations

import math
from enum import Enum
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ... import config
from ...errors import BagError
from ..keys import LOG_TIME_KEY, SOURCE_KEY
from .recording import Recorded, Series, applied_gap, first_tick_parameters, recorded_parameters

if TYPE_CHECKING:
    from collections.abc import Sequence
    from pathlib import Path

MAX_WIND_SHIFT_TICKS = 50
"""How far a wind input of a live bag may be moved to where the recorded load/wind shows it."""


class TimeBase(Enum):
    """When a bag's inputs took effect; the value is the one of ``validate --time-base``."""

    AUTO = 'auto'
    """The exactest the bag allows (TimeBase.choose)."""
    APPLIED = 'applied'
    """The node's ~/applied/* topics: what it fed the physics, at the ticks their stamps name."""
    LOG = 'log'
    """Log times are sim times (bags of simulate, bags recorded in sim time)."""
    RECEIVE = 'receive'
    """Log times are receive times (a live bag without the applied topics): approximate."""
    BAG_START = 'bag-start'
    """No simulator outputs: sim time 0 is the bag's first message."""

    @property
    def words(self) -> str:
        """Return the time base as the report names it."""
        return 'bag start' if self is TimeBase.BAG_START else self.value

    @classmethod
    def of(cls, value: TimeBase | str) -> TimeBase:
        """Return the time base of a value of --time-base.

        Raises:
            BagError: value names no time base.
        """
        try:
            return cls(value)
        except ValueError:
            msg = f'time base {value!r} is not one of {", ".join(b.value for b in cls)}'
            raise BagError(msg) from None

    def choose(self, custom: dict[str, str], outputs: Series | None, gap: str) -> TimeBase:
        """Return self, or for AUTO the time base the bag allows (custom_data, outputs, applied_gap)."""
        if self is not TimeBase.AUTO:
            return self
        if outputs is None:
            return TimeBase.BAG_START
        if not gap:
            return TimeBase.APPLIED
        if custom.get(LOG_TIME_KEY) == 'sim' or custom.get(SOURCE_KEY) == 'offline simulate':
            return TimeBase.LOG
        if np.array_equal(outputs.time_ns, outputs.log_ns):
            return TimeBase.LOG
        return TimeBase.RECEIVE

    def clock(self, outputs: Series | None, *, start_ns: int, dt_ns: int) -> Clock:
        """Return the strategy that places log times on the sim time axis."""
        return _CLOCKS[self](outputs, start_ns, dt_ns)


class Clock:
    """The log time base: log times are sim times. Subclasses: the other time bases."""

    needs_outputs = True
    """Whether the time base needs simulator outputs in the bag."""
    explains_gap = True
    """Whether, approximate, the report says why the applied stream was not taken."""

    def __init__(self, outputs: Series | None, start_ns: int, dt_ns: int) -> None:
        self._outputs = outputs
        self._start = start_ns
        self._dt = dt_ns

    def exact(self, custom: dict[str, str]) -> bool:
        """Tell whether inputs placed so are those the run took (bags of simulate)."""
        return custom.get(SOURCE_KEY) == 'offline simulate'

    def input_time(self, log_ns: int) -> int | None:
        """Return when an input logged at log_ns takes effect; None if after the last output."""
        return log_ns

    def sample_time(self, log_ns: np.ndarray) -> np.ndarray:
        """Return the sim times (ns, float) of reference samples logged at log_ns."""
        return log_ns.astype(float)


class _BagStart(Clock):
    """Sim time 0 is the bag's first message."""

    needs_outputs = False
    explains_gap = False

    def exact(self, custom: dict[str, str]) -> bool:
        return False

    def input_time(self, log_ns: int) -> int | None:
        return log_ns - self._start

    def sample_time(self, log_ns: np.ndarray) -> np.ndarray:
        return (log_ns - self._start).astype(float)


class _Receive(Clock):
    """Log times are receive times: an input takes effect at the tick of the first output received after it."""

    def exact(self, custom: dict[str, str]) -> bool:
        return False

    def input_time(self, log_ns: int) -> int | None:
        recv, stamps = self._outputs.log_ns, self._outputs.time_ns  # type: ignore[union-attr]
        i = int(np.searchsorted(recv, log_ns, side='right'))
        if i == len(recv):
            return None
        return max(0, int(stamps[i]) - self._dt)

    def sample_time(self, log_ns: np.ndarray) -> np.ndarray:
        recv, stamps = self._outputs.log_ns, self._outputs.time_ns  # type: ignore[union-attr]
        return np.interp(log_ns.astype(float), recv.astype(float), stamps.astype(float), left=np.nan, right=np.nan)


class _Applied(_Receive):
    """The inputs are the applied stream, stamped with their ticks; reference samples go by receive time."""

    explains_gap = False

    def exact(self, custom: dict[str, str]) -> bool:
        return True


_CLOCKS: dict[TimeBase, type[Clock]] = {
    TimeBase.APPLIED: _Applied, TimeBase.LOG: Clock, TimeBase.RECEIVE: _Receive, TimeBase.BAG_START: _BagStart,
}


class Plan(NamedTuple):
    """How to replay: the parameters at sim time 0 and the inputs placed in sim time."""

    base: TimeBase
    values: dict[str, Any]
    where: str
    inputs: list[tuple[int, str, Any]]
    """Interface inputs (sim time, key, message), for the time bases but applied."""
    applied: dict[str, list[tuple[int, Any]]]
    """The applied stream, for the applied time base."""
    skipped: int
    aligned: int
    exact: bool
    why_approximate: str


def _one_run(bag: Path, recorded: Recorded) -> None:
    restarts = [t for t, (first, _) in recorded.applied['parameters'][1:] if first]
    if restarts:
        msg = (
            f'{bag}: ~/applied/parameters starts again at {restarts[0] * 1e-9:.9g} s (a ~/reset during the'
            ' recording?): validate one run per bag'
        )
        raise BagError(msg)


def _stamps_forward(bag: Path, outputs: Series | None) -> None:
    if outputs is not None and np.any(np.diff(outputs.time_ns) < 0):
        i = int(np.argmax(np.diff(outputs.time_ns) < 0))
        msg = (
            f'{bag}: output stamps go back from {outputs.time_ns[i] * 1e-9:.9g} s to'
            f' {outputs.time_ns[i + 1] * 1e-9:.9g} s (a ~/reset?): validate one run per bag'
        )
        raise BagError(msg)


def plan(
    bag: Path,
    info: Any,
    recorded: Recorded,
    *,
    choice: TimeBase | str,
    params: Sequence[Path],
    overrides: Sequence[str],
    align_wind: bool,
) -> tuple[Plan, Clock]:
    """Choose the time base and place every input on the sim time axis."""
    series = recorded.series
    outputs = next((series[k] for k in ('pose', 'joints', 'tension') if k in series), None)
    _one_run(bag, recorded)
    gap = applied_gap(recorded.applied)
    base = TimeBase.of(choice).choose(info.custom_data, outputs, gap)
    if base is TimeBase.APPLIED and gap:
        msg = f'{bag}: time base applied: {gap}'
        raise BagError(msg)
    if _CLOCKS[base].needs_outputs and outputs is None:
        msg = f'{bag}: time base {base.words!r} needs simulator outputs in the bag'
        raise BagError(msg)
    _stamps_forward(bag, outputs)
    if base is TimeBase.APPLIED:
        values, where = first_tick_parameters(bag, recorded.applied['parameters'][0][1][1], params, overrides)
    else:
        values, where = recorded_parameters(bag, info.custom_data, params, overrides)
        if values.get('anemometers.topics'):
            msg = (
                f'{bag}: the run fused further anemometers (anemometers.topics); without the'
                ' ~/applied/* topics validate re-simulates wind/speed and wind/velocity only'
            )
            raise BagError(msg)
    dt_ns = config.to_sim_params(values).integrator.dt_ns
    clock = base.clock(outputs, start_ns=info.start_ns, dt_ns=dt_ns)
    exact = clock.exact(info.custom_data)
    why = gap if not exact and clock.explains_gap else ''
    if base is TimeBase.APPLIED:
        return Plan(base, values, where, [], recorded.applied, 0, 0, True, ''), clock
    inputs = []
    skipped = 0
    for log_ns, key, msg_ in recorded.inputs:
        t = clock.input_time(log_ns)
        if t is None or t < 0:
            skipped += 1
            continue
        inputs.append((t, key, msg_))
    aligned = 0
    if base is TimeBase.RECEIVE and align_wind and 'wind' in series:
        inputs, aligned = align_wind_inputs(inputs, series['wind'], values, dt_ns=dt_ns)
    inputs.sort(key=lambda x: x[0])
    return Plan(base, values, where, inputs, {}, skipped, aligned, exact, why), clock


def align_wind_inputs(
    inputs: list[tuple[int, str, Any]],
    wind: Series,
    values: dict[str, Any],
    *,
    dt_ns: int,
) -> tuple[list[tuple[int, str, Any]], int]:
    """Move each wind input to the tick at which the recorded load/wind first shows it.

    Only with wind.profile 'none' (the wind at the load is then the input itself). A wind input
    placed at the tick starting at t is moved to t + j dt, |j| <= MAX_WIND_SHIFT_TICKS, for the
    first j whose recorded load/wind (stamped at the end of that tick) equals it, and no earlier
    than the tick the wind input before it went to: the recorder may log an input before or after
    the node took it (on a busy machine it lags, by a tick or several). One that no tick shows
    was overridden by the next wind input in the same tick: it goes to that one's tick (before
    it); failing that (the wind was stale) it stays.
    """
    if values.get('wind.profile') != 'none':
        return inputs, 0
    direction = float(values['wind.direction'])
    recorded = {int(t): v for t, v in zip(wind.time_ns, wind.values, strict=True)}
    limit = MAX_WIND_SHIFT_TICKS * dt_ns
    found: list[int | None] = []
    after = None  # the tick the last wind input was found at: the next one comes no earlier
    for t, key, msg in inputs:
        if key == 'wind_velocity':
            expected = np.array([msg.vector.x, msg.vector.y, msg.vector.z])
        elif key == 'wind_speed':
            expected = msg.data * np.array([math.cos(direction), math.sin(direction), 0.0])
        else:
            found.append(t)
            continue
        first = -MAX_WIND_SHIFT_TICKS if after is None else max(-MAX_WIND_SHIFT_TICKS, (after - t) // dt_ns)
        shown = next((t + j * dt_ns for j in range(first, MAX_WIND_SHIFT_TICKS + 1)
                      if (shown_at := recorded.get(t + (j + 1) * dt_ns)) is not None
                      and np.array_equal(shown_at, expected)), None)
        found.append(shown)
        after = after if shown is None else shown
    winds = [i for i, (_, key, _) in enumerate(inputs) if key in ('wind_speed', 'wind_velocity')]
    for i, nxt in reversed(list(zip(winds, [*winds[1:], None], strict=True))):  # last first
        if found[i] is None:
            later = found[nxt] if nxt is not None else None
            t = inputs[i][0]
            found[i] = later if later is not None and 0 <= later - t <= limit else t
    placed = [t if f is None else f for (t, _, _), f in zip(inputs, found, strict=True)]
    moved = sum(1 for (t, _, _), f in zip(inputs, placed, strict=True) if f != t)
    return [(f, key, msg) for (_, key, msg), f in zip(inputs, placed, strict=True)], moved
