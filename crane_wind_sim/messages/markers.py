"""Markers that draw the crane, the rope, the load, the wind and the tension (RViz 2, Foxglove).

ROS-free: a marker array is a rosbags message object of interface.TYPESTORE. The node publishes
its CDR bytes on ~/markers; `crane-wind-sim simulate --markers` writes it into the bag.

Every array holds the same markers, by namespace and id, so a display can toggle each part. Each is
ADD (create or replace) with lifetime 0 (never expires): a display keeps the last one it got, so a
bag replays, pauses and seeks cleanly and a paused or lockstep node stays on screen. A part with
nothing to show (the wind arrow in calm air, a jib or turret of zero length, the base of a crane with
its pivot at ground level) is sent as DELETE under its id, so nothing stale stays behind.

    namespace  id  type              what
    crane      0   CYLINDER          slew base, on the slew axis from the ground to Z0
    crane      1   LINE_STRIP        turret, from the slew axis at Z0 to the jib pivot O2
    crane      2   LINE_STRIP        jib, from O2 to the boom tip
    rope       0   LINE_STRIP        boom tip to hook; red while slack
    load       0   CUBE              the load's box: its size, at its centre of mass, its orientation
    wind       0   ARROW             the wind at the load: along it, ending upwind of the box,
                                     wind_arrow_scale m per m/s long, coloured by the safety level
    wind       1   TEXT_VIEW_FACING  wind speed and safety level, under the load
    tension    0   TEXT_VIEW_FACING  rope tension, at the rope's middle

With a hook block (hook.mass > 0) the rope ends at it, and two more follow:

    hook       0   SPHERE            the hook block, at its position
    sling      0   LINE_STRIP        hook block to the load's hook point; red while slack

Widths and text heights follow the load's largest edge, so the paper's crane and its wind tunnel
both come out readable.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from .. import config, stamps
from ..core import Snapshot
from ..core.params import IntegratorParams
from ..core.rotation import quat_to_matrix
from ..core.safety import PAPER_BANDS, paper_band
from ..errors import ParameterError
from .interface import TYPESTORE, Topic

Vec3 = tuple[float, float, float]
Rgba = tuple[float, float, float, float]

_T = TYPESTORE.types
_M: Any = _T['visualization_msgs/msg/Marker']  # its constants (ADD, ARROW, ...) are class attributes

TOPIC = Topic('~/markers', 'visualization_msgs/msg/MarkerArray', 'output',
              'the crane, rope, load, wind and tension drawn for RViz and Foxglove, at `markers.rate_hz`')
"""The markers' topic (/crane_wind_sim/markers in the root namespace)."""



class WindLevel(IntEnum):
    """The wind-safety level that colours the wind arrow.

    NORMAL, RESTRICTED, STOP and STALE have the values of diagnostic_msgs/DiagnosticStatus OK,
    WARN, ERROR and STALE, so a diagnostic level can be passed as it is. ANCHOR is the paper's band
    between restricted and stop (17-20 m/s: anchor the crane, halve the load), which diagnostics
    report as WARN.
    """

    NORMAL = 0
    RESTRICTED = 1
    STOP = 2
    STALE = 3
    """No fresh wind measurement."""
    ANCHOR = 4


LEVEL_COLOURS: dict[WindLevel, Rgba] = {
    WindLevel.NORMAL: (0.1, 0.8, 0.1, 1.0),
    WindLevel.RESTRICTED: (1.0, 0.85, 0.0, 1.0),
    WindLevel.ANCHOR: (1.0, 0.45, 0.0, 1.0),
    WindLevel.STOP: (0.9, 0.0, 0.0, 1.0),
    WindLevel.STALE: (0.5, 0.5, 0.5, 1.0),
}
"""Colour (r, g, b, a) of the wind arrow and label at each level: green, yellow, orange, red, grey."""

_BAND_LEVELS = (WindLevel.NORMAL, WindLevel.RESTRICTED, WindLevel.ANCHOR, WindLevel.STOP)
"""The level of each of the paper's bands (core.safety.PAPER_BANDS), in order."""

LEVEL_TEXT: dict[WindLevel, str] = {
    **{level: band.action for level, band in zip(_BAND_LEVELS, PAPER_BANDS)},
    WindLevel.STALE: 'stale',
}

CRANE_COLOUR: Rgba = (1.0, 0.7, 0.0, 1.0)
ROPE_COLOUR: Rgba = (0.85, 0.85, 0.85, 1.0)
SLACK_ROPE_COLOUR: Rgba = (0.9, 0.0, 0.0, 1.0)
LOAD_COLOUR: Rgba = (0.25, 0.45, 0.8, 1.0)
HOOK_COLOUR: Rgba = (0.3, 0.3, 0.3, 1.0)
TEXT_COLOUR: Rgba = (1.0, 1.0, 1.0, 1.0)

# Sizes as fractions of the load's largest edge.
_BASE_DIAMETER = 0.4
_JIB_WIDTH = 0.12
_ROPE_WIDTH = 0.02
_SHAFT_DIAMETER = 0.06
_TEXT_HEIGHT = 0.25
_HOOK_DIAMETER = 0.15

_EPS = 1e-9
"""Parts shorter than this (m) are deleted rather than drawn."""


def wind_level(speed: float) -> WindLevel:
    """Return the level of the paper's band (core.safety.paper_band) that a wind speed is in."""
    return _BAND_LEVELS[PAPER_BANDS.index(paper_band(speed))]


def _level(level: int) -> WindLevel:
    try:
        return WindLevel(int(level))
    except ValueError:
        known = ', '.join(f'{x.value} {x.name}' for x in WindLevel)
        msg = f'unknown wind level {level!r} (known: {known})'
        raise ValueError(msg) from None


@dataclass(frozen=True)
class MarkerParams:
    """What the markers need besides the state.

    Attributes:
        load_size: The load's box edges (a, b, c) along body x, y, z, m.
        pivot_radius: R0, radius of the jib pivot from the slew axis, m.
        pivot_height: Z0, height of the jib pivot, m.
        wind_arrow_scale: Length of the wind arrow per wind speed, m per m/s.
        frame_id: Frame of the markers (the world frame).
        hook_offset: With a hook block, the load's hook point in its body frame, m (the sling's
            lower end); None: no hook block, no hook and sling markers.
    """

    load_size: Vec3 = (2.21, 0.85, 0.85)
    pivot_radius: float = 1.25
    pivot_height: float = 1.55
    wind_arrow_scale: float = 0.2
    frame_id: str = 'world'
    hook_offset: Vec3 | None = None

    def __post_init__(self) -> None:
        size = tuple(float(v) for v in self.load_size)
        if len(size) != 3 or not all(math.isfinite(v) and v > 0.0 for v in size):
            msg = f'markers: load size must be three positive edges, m, got {list(self.load_size)!r}'
            raise ParameterError(msg)
        object.__setattr__(self, 'load_size', size)
        if self.hook_offset is not None:
            hook = tuple(float(v) for v in self.hook_offset)
            if len(hook) != 3 or not all(math.isfinite(v) for v in hook):
                msg = f'markers: hook offset must be three finite numbers, m, got {list(self.hook_offset)!r}'
                raise ParameterError(msg)
            object.__setattr__(self, 'hook_offset', hook)
        for name in ('pivot_radius', 'pivot_height'):
            if not math.isfinite(getattr(self, name)):
                msg = f'markers: {name} must be finite, got {getattr(self, name)!r}'
                raise ParameterError(msg)
        if not (math.isfinite(self.wind_arrow_scale) and self.wind_arrow_scale >= 0.0):
            msg = f'markers.wind_arrow_scale must be finite and not negative, got {self.wind_arrow_scale!r}'
            raise ParameterError(msg)

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> MarkerParams:
        """Return the marker parameters of flat parameter values (config.resolve; defaults fill gaps).

        Raises:
            ParameterError: A value is invalid; the message names the parameter.
        """
        v = config.defaults()
        v.update({name: config.check_value(name, value) for name, value in values.items()})
        hook_offset = None
        if v['hook.mass'] > 0.0:  # the load's hook point: load.hook_offset, [] the top face's centre
            hook_offset = tuple(v['load.hook_offset']) or (0.0, 0.0, 0.5 * v['load.size'][2])
        return cls(
            load_size=tuple(v['load.size']),  # type: ignore[arg-type]
            pivot_radius=v['crane.pivot_radius'],
            pivot_height=v['crane.pivot_height'],
            wind_arrow_scale=v['markers.wind_arrow_scale'],
            frame_id=v['frame_id'],
            hook_offset=hook_offset,  # type: ignore[arg-type]
        )


def period_ns(rate_hz: float) -> int | None:
    """Return the markers' period in sim time, ns, of markers.rate_hz; None if 0 (off)."""
    if rate_hz == 0.0:
        return None
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        msg = f'markers.rate_hz must be positive or 0 (off), got {rate_hz!r}'
        raise ParameterError(msg)
    if rate_hz < IntegratorParams.SMALLEST_RATE_HZ:
        msg = f'markers.rate_hz must be 0 (off) or at least {IntegratorParams.SMALLEST_RATE_HZ:g} Hz, got {rate_hz!r}'
        raise ParameterError(msg)
    return max(1, round(stamps.NS_PER_S / rate_hz))


def due(time_ns: int, last_ns: int | None, period: int) -> bool:
    """Tell whether the tick at time_ns sends markers: the first tick, then the first in each period.

    Args:
        time_ns: Sim time of the tick, ns.
        last_ns: Sim time of the last tick that sent markers, None if none yet.
        period: The period, ns (period_ns).
    """
    return last_ns is None or time_ns // period != last_ns // period


def pivot(joint_positions: Sequence[float], pivot_radius: float, pivot_height: float) -> Vec3:
    """Return the jib pivot O2, m: at R0 from the slew axis, height Z0, turning with the slew."""
    alpha = joint_positions[0]
    return (pivot_radius * math.cos(alpha), pivot_radius * math.sin(alpha), pivot_height)


# Messages -----------------------------------------------------------------------------------


def _point(v: Sequence[float]) -> Any:
    return _T['geometry_msgs/msg/Point'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _pose(position: Sequence[float] = (0.0, 0.0, 0.0), wxyz: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> Any:
    w, x, y, z = (float(c) for c in wxyz)
    return _T['geometry_msgs/msg/Pose'](
        position=_point(position), orientation=_T['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w)
    )


def _colour(rgba: Rgba) -> Any:
    return _T['std_msgs/msg/ColorRGBA'](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _marker(
    header: Any,
    ns: str,
    marker_id: int,
    kind: int,
    *,
    action: int = _M.ADD,
    pose: Any = None,
    scale: Vec3 = (1.0, 1.0, 1.0),
    colour: Rgba = (1.0, 1.0, 1.0, 1.0),
    points: Sequence[Sequence[float]] = (),
    text: str = '',
) -> Any:
    return _M(
        header=header,
        ns=ns,
        id=marker_id,
        type=kind,
        action=action,
        pose=_pose() if pose is None else pose,
        scale=_T['geometry_msgs/msg/Vector3'](x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
        color=_colour(colour),
        lifetime=_T['builtin_interfaces/msg/Duration'](sec=0, nanosec=0),
        frame_locked=False,
        points=[_point(p) for p in points],
        colors=[],
        texture_resource='',
        texture=_T['sensor_msgs/msg/CompressedImage'](
            header=_T['std_msgs/msg/Header'](
                stamp=_T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''
            ),
            format='',
            data=np.zeros(0, dtype=np.uint8),
        ),
        uv_coordinates=[],
        text=text,
        mesh_resource='',
        mesh_file=_T['visualization_msgs/msg/MeshFile'](filename='', data=np.zeros(0, dtype=np.uint8)),
        mesh_use_embedded_materials=False,
    )


def _line(header: Any, ns: str, marker_id: int, a: Vec3, b: Vec3, width: float, colour: Rgba) -> Any:
    if math.dist(a, b) < _EPS:
        return _marker(header, ns, marker_id, _M.LINE_STRIP, action=_M.DELETE)
    return _marker(header, ns, marker_id, _M.LINE_STRIP, scale=(width, 0.0, 0.0), colour=colour, points=(a, b))


def tension_text(tension: float, *, slack: bool = False) -> str:
    """Return the label of a rope tension, N: 'T = 11.77 kN', 'T = 1.305 N', '... (slack)'."""
    text = f'T = {tension / 1000.0:.4g} kN' if abs(tension) >= 1000.0 else f'T = {tension:.4g} N'
    return f'{text} (slack)' if slack else text


def wind_text(speed: float, level: WindLevel) -> str:
    """Return the label of the wind: speed and level, e.g. '12.3 m/s: restricted'."""
    return f'{speed:.3g} m/s: {LEVEL_TEXT[level]}'


def marker_array(snap: Snapshot, params: MarkerParams, *, level: int | None = None) -> Any:
    """Return the markers of a snapshot, stamped with its sim time.

    Args:
        snap: What the simulation shows.
        params: Sizes, crane geometry, arrow scale and frame.
        level: Wind-safety level of the arrow's colour (a WindLevel or a diagnostic level 0-3);
            None: the paper's level of the wind speed at the load (wind_level).

    Returns:
        A visualization_msgs/msg/MarkerArray (rosbags object) with the markers listed in the
        module's docstring, in that order (the hook and the sling only with params.hook_offset).

    Raises:
        ValueError: The level is not a WindLevel.
    """
    t = snap.time_ns
    header = _T['std_msgs/msg/Header'](
        stamp=stamps.stamp(t, _T['builtin_interfaces/msg/Time']),
        frame_id=params.frame_id,
    )
    size = params.load_size
    unit = max(size)
    text_height = _TEXT_HEIGHT * unit
    z0 = params.pivot_height
    o2 = pivot(snap.joint_positions, params.pivot_radius, z0)
    tip: Vec3 = tuple(snap.boom_tip)  # type: ignore[assignment]
    hook: Vec3 = tuple(snap.hook)  # type: ignore[assignment]
    p: Vec3 = tuple(snap.position)  # type: ignore[assignment]

    if abs(z0) < _EPS:
        base = _marker(header, 'crane', 0, _M.CYLINDER, action=_M.DELETE)
    else:
        diameter = _BASE_DIAMETER * unit
        base = _marker(
            header, 'crane', 0, _M.CYLINDER, pose=_pose((0.0, 0.0, 0.5 * z0)),
            scale=(diameter, diameter, abs(z0)), colour=CRANE_COLOUR,
        )
    turret = _line(header, 'crane', 1, (0.0, 0.0, z0), o2, _JIB_WIDTH * unit, CRANE_COLOUR)
    jib = _line(header, 'crane', 2, o2, tip, _JIB_WIDTH * unit, CRANE_COLOUR)
    rope = _line(
        header, 'rope', 0, tip, hook, _ROPE_WIDTH * unit, SLACK_ROPE_COLOUR if snap.slack else ROPE_COLOUR
    )
    load = _marker(
        header, 'load', 0, _M.CUBE, pose=_pose(p, snap.orientation), scale=size, colour=LOAD_COLOUR
    )

    speed = math.sqrt(sum(w * w for w in snap.wind))
    lvl = wind_level(speed) if level is None else _level(level)
    colour = LEVEL_COLOURS[lvl]
    length = params.wind_arrow_scale * speed
    if length < _EPS:
        arrow = _marker(header, 'wind', 0, _M.ARROW, action=_M.DELETE)
    else:
        direction = tuple(w / speed for w in snap.wind)
        reach = 0.5 * math.sqrt(sum(s * s for s in size))  # the box's bounding sphere
        end = tuple(c - reach * d for c, d in zip(p, direction))
        start = tuple(e - length * d for e, d in zip(end, direction))
        shaft = _SHAFT_DIAMETER * unit
        head = min(0.3 * length, 3.0 * shaft)
        arrow = _marker(
            header, 'wind', 0, _M.ARROW, scale=(shaft, 2.0 * shaft, head), colour=colour, points=(start, end)
        )
    below = (p[0], p[1], p[2] - 0.5 * math.sqrt(sum(s * s for s in size)) - text_height)
    wind_label = _marker(
        header, 'wind', 1, _M.TEXT_VIEW_FACING, pose=_pose(below), scale=(0.0, 0.0, text_height),
        colour=colour, text=wind_text(speed, lvl),
    )
    middle = tuple(0.5 * (a + b) for a, b in zip(tip, hook))
    tension = _marker(
        header, 'tension', 0, _M.TEXT_VIEW_FACING, pose=_pose(middle), scale=(0.0, 0.0, text_height),
        colour=TEXT_COLOUR, text=tension_text(snap.tension, slack=snap.slack),
    )
    parts = [base, turret, jib, rope, load, arrow, wind_label, tension]
    if params.hook_offset is not None:  # a hook block: snap.hook is where the rope ends, the hook block
        d = _HOOK_DIAMETER * unit
        parts.append(_marker(header, 'hook', 0, _M.SPHERE, pose=_pose(hook), scale=(d, d, d), colour=HOOK_COLOUR))
        r = quat_to_matrix(snap.orientation)
        h = params.hook_offset
        point = tuple(p[i] + r[i][0] * h[0] + r[i][1] * h[1] + r[i][2] * h[2] for i in range(3))
        parts.append(_line(header, 'sling', 0, hook, point, _ROPE_WIDTH * unit,  # type: ignore[arg-type]
                           SLACK_ROPE_COLOUR if snap.slack else ROPE_COLOUR))
    return _T['visualization_msgs/msg/MarkerArray'](markers=parts)
