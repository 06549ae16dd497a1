"""Wind-source specs: one line that names a source, for the wind_publisher node and `simulate --wind`.

A spec is parsed here once and used by both, so that the same spec gives the same wind online
and offline (see SPEC_HELP for the format). The sources themselves are in core.wind.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from .. import stamps
from ..core.checks import NumberError, number
from ..core.wind import (
    Constant,
    ExtremeOperatingGust,
    Kaimal,
    Ramp,
    Recorded,
    WindSource,
    align_with_mean,
    meteorological_to_enu,
    to_world,
    turbulence_intensity,
)
from ..errors import InputError, ParameterError
from ..messages.interface import TYPESTORE
from .offline import InputMessage
from .wind_data import read_toa5

_T = TYPESTORE.types

SPEC_HELP = """\
wind source spec (--wind, and the wind_publisher's parameter `source`):
  KIND[:KEY=VALUE,...]   e.g. eog:mean=10,gust=6,start=5   kaimal:mean=12,class=A,seed=3
  constant  speed=M/S (0)
  ramp      final=M/S, initial=M/S (0), start=S (0), duration=S (0: a step)
            (the paper's wind tunnel: ramp:final=5.3,duration=12)
  eog       mean=M/S, gust=M/S, start=S (0), period=S (10.5): IEC 61400-1 ed. 3 extreme
            operating gust V - 0.37 V_gust sin(3 pi t/T)(1 - cos(2 pi t/T)), peak V + 0.74 V_gust
  kaimal    mean=M/S, class=A+|A|B|C (B) or intensity=I_REF, height=M (10), seed=INT (0),
            components=1|3 (1: u only; 3: u, v, w), dt=S (0.05), duration=S (3600; the series
            repeats after it): Kaimal turbulence, sigma = I_ref (0.75 mean + 5.6)
  file      path=PATH: a TOA5 file (Campbell Scientific) or a CSV with a header row and columns
            time,speed or time,u,v,w (s, m/s); bad TOA5 samples (diag_csat != 0) are dropped;
            linear between samples, held before the first and after the last;
            start=S (0: the record's time at t = 0), scale=FACTOR (1),
            mode=speed|vector (speed: the horizontal speed, along the direction; vector: the
            record's axes turned so that its mean horizontal wind is along the direction)
  any kind  towards=RAD (0: ENU, where the air goes, 0 = +X) or from_deg=DEG (meteorological:
            where it comes from, clockwise from north; from_deg=270 blows towards +X),
            topic=speed|velocity|both (velocity), rate=HZ (20)
  wind/velocity carries the vector (world frame); wind/speed the horizontal speed, which the
  simulator turns by its own wind.direction. Time t is sim time from 0 (wall time: since start)."""

TOPICS = ('speed', 'velocity', 'both')

_KEYS: dict[str, tuple[str, ...]] = {
    'constant': ('speed',),
    'ramp': ('initial', 'final', 'start', 'duration'),
    'eog': ('mean', 'gust', 'start', 'period'),
    'kaimal': ('mean', 'class', 'intensity', 'height', 'seed', 'duration', 'dt', 'components'),
    'file': ('path', 'start', 'scale', 'mode'),
}
_REQUIRED: dict[str, tuple[str, ...]] = {
    'constant': (), 'ramp': ('final',), 'eog': ('mean', 'gust'), 'kaimal': ('mean',), 'file': ('path',),
}
_COMMON = ('towards', 'from_deg', 'topic', 'rate')


class WindSpec(NamedTuple):
    """A parsed spec."""

    text: str
    kind: str
    source: WindSource
    towards: float
    """Where the mean wind goes, ENU, rad."""
    topic: str
    """'speed', 'velocity' or 'both'."""
    rate_hz: float

    def world(self, t: npt.ArrayLike) -> np.ndarray:
        """Return the wind (n, 3), world frame, m/s, at times t (s)."""
        return to_world(self.source.sample(t), self.towards)

    def keys(self) -> tuple[str, ...]:
        """Return the INPUTS keys it publishes on."""
        return {'speed': ('wind_speed',), 'velocity': ('wind_velocity',)}.get(
            self.topic, ('wind_speed', 'wind_velocity')
        )


def _number(text: str, key: str, spec: str) -> float:
    """Return the number of KEY=text if it passes core.checks.number() (finite, within +-1e9)."""
    try:
        value = float(text)
    except ValueError:
        msg = f'{key}={text!r} is not a number'
        raise ParameterError(msg) from None
    try:
        return number(key, value)
    except NumberError as exc:
        msg = f'{key}={text!r}: {exc.problem}'
        raise ParameterError(msg) from None


def _integer(text: str, key: str, spec: str) -> int:
    try:
        return int(text)
    except ValueError:
        msg = f'{key}={text!r} is not an integer'
        raise ParameterError(msg) from None


def parse_wind_spec(text: str) -> WindSpec:
    """Return the source a spec names (format: SPEC_HELP).

    Raises:
        ParameterError: Unknown kind or key, a missing or malformed value, or values the source refuses.
        InputError: A recorded file is missing or malformed.
    """
    spec = text.strip()
    kind, _, rest = spec.partition(':')
    kind = kind.strip().lower()
    if kind not in _KEYS:
        msg = f'wind spec {spec!r}: unknown kind {kind!r} (known: {", ".join(_KEYS)})'
        raise ParameterError(msg)
    values: dict[str, str] = {}
    for item in (x for x in rest.split(',') if x.strip()):
        key, eq, value = item.partition('=')
        key = key.strip().lower()
        if not eq or not value.strip():
            msg = f'wind spec {spec!r}: {item.strip()!r} is not KEY=VALUE'
            raise ParameterError(msg)
        if key not in _KEYS[kind] and key not in _COMMON:
            known = ', '.join(_KEYS[kind] + _COMMON)
            msg = f'wind spec {spec!r}: unknown key {key!r} for {kind} (known: {known})'
            raise ParameterError(msg)
        if key in values:
            msg = f'wind spec {spec!r}: {key} given twice'
            raise ParameterError(msg)
        values[key] = value.strip()
    missing = [k for k in _REQUIRED[kind] if k not in values]
    if missing:
        msg = f'wind spec {spec!r}: {kind} needs {", ".join(f"{k}=" for k in missing)}'
        raise ParameterError(msg)
    if 'towards' in values and 'from_deg' in values:
        msg = f'wind spec {spec!r}: give towards= or from_deg=, not both'
        raise ParameterError(msg)
    topic = values.get('topic', 'velocity').lower()
    if topic not in TOPICS:
        msg = f'wind spec {spec!r}: topic must be one of {", ".join(TOPICS)}, got {topic!r}'
        raise ParameterError(msg)
    try:
        towards = 0.0
        if 'towards' in values:
            towards = _number(values['towards'], 'towards', spec)
        elif 'from_deg' in values:
            towards = meteorological_to_enu(math.radians(_number(values['from_deg'], 'from_deg', spec)))
        rate = number('rate', _number(values.get('rate', '20'), 'rate', spec), low=0.0, high=1.0e4, low_open=True,
                      smallest=1.0e-3, unit=' Hz')
        source = _source(kind, values, spec)
    except ParameterError as exc:
        msg = f'wind spec {spec!r}: {exc}'
        raise ParameterError(msg) from None
    return WindSpec(spec, kind, source, towards, topic, rate)



def _source(kind: str, v: dict[str, str], spec: str) -> WindSource:
    def num(key: str, default: float) -> float:
        return _number(v[key], key, spec) if key in v else default

    if kind == 'constant':
        return Constant(num('speed', 0.0))
    if kind == 'ramp':
        return Ramp(num('initial', 0.0), num('final', 0.0), num('start', 0.0), num('duration', 0.0))
    if kind == 'eog':
        return ExtremeOperatingGust(num('mean', 0.0), num('gust', 0.0), num('start', 0.0), num('period', 10.5))
    if kind == 'kaimal':
        if 'class' in v and 'intensity' in v:
            msg = 'give class= or intensity=, not both'
            raise ParameterError(msg)
        intensity = num('intensity', 0.0) if 'intensity' in v else turbulence_intensity(v.get('class', 'B'))
        return Kaimal(
            mean=num('mean', 0.0), intensity=intensity, height=num('height', 10.0),
            seed=_integer(v.get('seed', '0'), 'seed', spec), duration=num('duration', 3600.0),
            dt=num('dt', 0.05), components=_integer(v.get('components', '1'), 'components', spec),
        )
    mode = v.get('mode', 'speed').lower()
    if mode not in ('speed', 'vector'):
        msg = f'mode must be speed or vector, got {mode!r}'
        raise ParameterError(msg)
    return recorded_source(Path(v['path']), start=num('start', 0.0), scale=num('scale', 1.0), mode=mode)


def read_series(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Return (times s from the first sample, (n, 3) wind) of a TOA5 file or a CSV of time,speed or time,u,v,w.

    TOA5 samples the instrument flagged bad are dropped; its velocities are in the sonic head's axes.

    Raises:
        InputError: The file is missing or malformed.
    """
    try:
        with path.open(encoding='utf-8', errors='replace', newline='') as f:
            first = f.readline()
    except OSError as exc:
        msg = f'{path}: cannot read: {exc.strerror or exc}'
        raise InputError(msg) from None
    if first.startswith(('TOA5', '"TOA5"')):
        rec = read_toa5(path)
        good = rec.good
        if not np.any(good):
            msg = f'{path}: no good samples'
            raise InputError(msg)
        return rec.time[good], rec.velocity[good]
    rows = list(csv.reader(path.read_text(encoding='utf-8').splitlines()))
    header = [h.strip().lower() for h in rows[0]] if rows else []
    for names in (('time', 'u', 'v', 'w'), ('time', 'speed')):
        if all(n in header for n in names):
            cols = [header.index(n) for n in names]
            break
    else:
        msg = f'{path}: a wind CSV needs a header with time,speed or time,u,v,w; got {header!r}'
        raise InputError(msg)
    data = []
    for n, row in enumerate(rows[1:], start=2):
        if not any(x.strip() for x in row):
            continue
        try:
            data.append([float(row[c]) for c in cols])
        except (ValueError, IndexError):
            msg = f'{path}: line {n}: malformed row {",".join(row)[:80]!r}'
            raise InputError(msg) from None
    if not data:
        msg = f'{path}: no samples'
        raise InputError(msg)
    a = np.array(data)
    wind = np.zeros((a.shape[0], 3))
    wind[:, : a.shape[1] - 1] = a[:, 1:]
    if np.any(np.diff(a[:, 0]) <= 0.0) or not np.all(np.isfinite(a)):
        msg = f'{path}: times must increase and values be finite'
        raise InputError(msg)
    return a[:, 0] - a[0, 0], wind


def recorded_source(path: Path, *, start: float = 0.0, scale: float = 1.0, mode: str = 'speed') -> Recorded:
    """Return a recorded series as a source: sample at record time start + t, scaled (see SPEC_HELP).

    Raises:
        InputError: The file is missing or malformed.
        ParameterError: A bad scale or mode.
    """
    if not (math.isfinite(scale) and scale >= 0.0):
        msg = f'scale must be a non-negative number, got {scale!r}'
        raise ParameterError(msg)
    time, velocity = read_series(path)
    if mode == 'speed':
        wind = np.zeros_like(velocity)
        wind[:, 0] = np.hypot(velocity[:, 0], velocity[:, 1])
    elif mode == 'vector':
        wind = align_with_mean(velocity)
    else:
        msg = f'mode must be speed or vector, got {mode!r}'
        raise ParameterError(msg)
    return Recorded(time - start, scale * wind)


# Messages -----------------------------------------------------------------------------------


def _message(key: str, time_ns: int, vector: tuple[float, float, float], frame_id: str) -> Any:
    x, y, z = vector
    if key == 'wind_speed':
        return _T['std_msgs/msg/Float64'](data=math.hypot(x, y))
    stamp = stamps.stamp(time_ns, _T['builtin_interfaces/msg/Time'])
    return _T['geometry_msgs/msg/Vector3Stamped'](
        header=_T['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id),
        vector=_T['geometry_msgs/msg/Vector3'](x=x, y=y, z=z),
    )


def messages(
    spec: WindSpec, time_ns: int, *, frame_id: str = 'world', stamp_ns: int | None = None
) -> list[tuple[str, Any]]:
    """Return the (INPUTS key, rosbags message) pairs a spec publishes at source time time_ns.

    wind/velocity is stamped stamp_ns (default: time_ns).
    """
    vector = tuple(float(c) for c in spec.world(time_ns * 1e-9)[0])
    stamp = time_ns if stamp_ns is None else stamp_ns
    return [(key, _message(key, stamp, vector, frame_id)) for key in spec.keys()]  # type: ignore[arg-type]


def message_times(spec: WindSpec, *, duration: float) -> list[int]:
    """Return when the messages of a spec go out from t = 0 to duration (s): round(k * 1e9 / rate) ns."""
    period_ns = 1e9 / spec.rate_hz
    count = math.floor(duration * spec.rate_hz + 1e-9) + 1
    return [round(k * period_ns) for k in range(count)]


def input_messages(spec: WindSpec, *, duration: float, frame_id: str = 'world') -> list[InputMessage]:
    """Return the input messages of a spec from t = 0 to duration (s), every 1/rate, for the offline loop.

    Message k is at round(k * 1e9 / rate) ns, so that a rate dividing the tick rate lands on ticks.
    """
    times = message_times(spec, duration=duration)
    world = spec.world(np.array(times) * 1e-9).tolist()
    return [
        InputMessage(t, key, _message(key, t, tuple(v), frame_id))  # type: ignore[arg-type]
        for t, v in zip(times, world)
        for key in spec.keys()
    ]


def held_wind(spec: WindSpec, ticks_ns: npt.ArrayLike, *, duration: float, wind_direction: float) -> np.ndarray:
    """Return the wind vector (n, 3) a simulation holds at each tick fed input_messages(spec, duration).

    A message takes effect at the first tick at or after it (as in the offline loop); a wind/speed
    message blows towards the simulator's wind_direction (rad, ENU), as Simulation.set_wind_speed
    does; with topic both the velocity, applied last, is in force. Calm before the first message.
    """
    times = message_times(spec, duration=duration)
    world = spec.world(np.array(times) * 1e-9).tolist()
    if spec.topic == 'speed':
        c, s = math.cos(wind_direction), math.sin(wind_direction)
        world = [[math.hypot(v[0], v[1]) * c, math.hypot(v[0], v[1]) * s, 0.0] for v in world]
    ticks = np.asarray(ticks_ns, dtype=np.int64)
    index = np.searchsorted(np.array(times, dtype=np.int64), ticks, side='right') - 1
    out = np.zeros((ticks.size, 3))
    held = index >= 0
    out[held] = np.array(world)[index[held]]
    return out
