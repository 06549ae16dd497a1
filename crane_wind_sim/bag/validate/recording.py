"""What a bag holds for validate: its inputs, the applied stream, the recorded outputs, its parameters."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ... import config
from ...core import JOINT_NAMES, Applied, InputError, ParameterError
from ...core.inputs import check_applied
from ...errors import BagError
from ...messages.interface import (
    APPLIED,
    OUTPUTS,
    applied_joints,
    base_acceleration,
    input_key,
    input_topics,
    parameter_values,
    resolve,
)
from ...stamps import stamp_ns
from ..keys import PARAMS_KEY
from ..reader import bag_info, read_messages

if TYPE_CHECKING:
    from collections.abc import Sequence

REFERENCE_TYPES = (
    'geometry_msgs/msg/PoseStamped',
    'geometry_msgs/msg/PoseWithCovarianceStamped',
    'geometry_msgs/msg/PointStamped',
    'geometry_msgs/msg/TransformStamped',
    'nav_msgs/msg/Odometry',
)


class Series(NamedTuple):
    """Recorded samples of one topic: sim time (ns, float for reference), log time, values."""

    time_ns: np.ndarray
    log_ns: np.ndarray
    values: np.ndarray


class Recorded(NamedTuple):
    """What a bag holds for validation."""

    inputs: list[tuple[int, str, Any]]
    """(log time, INPUTS key, message) of the interface's input topics."""
    series: dict[str, Series]
    applied: dict[str, list[tuple[int, Any]]]
    """APPLIED key -> (stamp, value) in stamp order: (velocity, position), a wind vector, or
    (first, name -> value) for parameters."""
    reference_frames: list[tuple[int, str]]
    """(log time, frame_id) of each reference sample."""


def open_bag(bag: Path) -> Any:
    """Return the bag's info once every topic is of a known type (checked before reading)."""
    info = bag_info(bag)
    if info.count == 0:
        msg = f'{bag}: empty bag, nothing to validate'
        raise BagError(msg)
    read_messages(bag)
    return info


def reference_type(bag: Path, info: Any, reference: str | None) -> str | None:
    """Return the message type of the reference topic (None without one), checked."""
    if reference is None:
        return None
    types = {t.topic: t.msgtype for t in info.topics}
    if reference not in types:
        msg = f'{bag}: no reference topic {reference!r} in the bag (it has {sorted(types)})'
        raise BagError(msg)
    if types[reference] not in REFERENCE_TYPES:
        msg = (
            f'{bag}: reference {reference!r} has type {types[reference]!r}, expected one of'
            f' {", ".join(REFERENCE_TYPES)}'
        )
        raise BagError(msg)
    return types[reference]


def _stamp(msg: Any) -> int:
    return stamp_ns(msg.header.stamp)


def _pose_of(msgtype: str, msg: Any) -> tuple[list[float], list[float] | None]:
    """Return the position and orientation (w, x, y, z; None for a point) of a pose-like message."""
    if msgtype == 'geometry_msgs/msg/PointStamped':
        p = msg.point
        return [p.x, p.y, p.z], None
    if msgtype == 'geometry_msgs/msg/TransformStamped':
        p, q = msg.transform.translation, msg.transform.rotation
    elif msgtype == 'geometry_msgs/msg/PoseStamped':
        p, q = msg.pose.position, msg.pose.orientation
    else:  # PoseWithCovarianceStamped, Odometry
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return [p.x, p.y, p.z], [q.w, q.x, q.y, q.z]


def _topics(namespace: str) -> dict[str, str]:
    """Return the OUTPUTS keys compared, by absolute topic name (and 'boom_tip', 'wind')."""
    return {resolve(OUTPUTS[k].name, namespace=namespace): k
            for k in ('pose', 'tension', 'joint_states', 'wind', 'boom_tip')}


def read(
    bag: Path,
    *,
    namespace: str,
    reference: str | None = None,
    reference_type: str | None = None,
) -> Recorded:
    """Read the inputs, the applied stream and the recorded series of a bag."""
    outputs = _topics(namespace)
    applied_topics = {resolve(t.name, namespace=namespace, node=config.NODE_NAME): k for k, t in APPLIED.items()}
    topics = dict(input_topics(namespace=namespace))
    topics.update({t: OUTPUTS[k].msgtype for t, k in outputs.items()})
    topics.update({t: APPLIED[k].msgtype for t, k in applied_topics.items()})
    if reference is not None and reference_type is not None:
        topics[reference] = reference_type
    inputs: list[tuple[int, str, Any]] = []
    rows: dict[str, list[tuple[int, int, list[float]]]] = {
        'pose': [], 'tension': [], 'joints': [], 'reference': [], 'wind': [], 'boom_tip': [],
    }
    applied: dict[str, list[tuple[int, Any]]] = {k: [] for k in APPLIED}
    frames: list[tuple[int, str]] = []
    for m in read_messages(bag, topics=topics):
        key = outputs.get(m.topic)
        if m.topic == reference:
            frames.append((m.time_ns, m.msg.header.frame_id))
            position, orientation = _pose_of(m.msgtype, m.msg)
            rows['reference'].append((m.time_ns, m.time_ns, position + (orientation or [])))
        elif key == 'pose':
            position, orientation = _pose_of(m.msgtype, m.msg)
            rows['pose'].append((_stamp(m.msg), m.time_ns, position + (orientation or [])))
        elif key == 'tension':
            f = m.msg.wrench.force
            rows['tension'].append((_stamp(m.msg), m.time_ns, [f.x, f.y, f.z]))
        elif key == 'joint_states':
            rows['joints'].append((_stamp(m.msg), m.time_ns, _joint_positions(bag, m)))
        elif key == 'wind':
            v = m.msg.vector
            rows['wind'].append((_stamp(m.msg), m.time_ns, [v.x, v.y, v.z]))
        elif key == 'boom_tip':
            p = m.msg.point
            rows['boom_tip'].append((_stamp(m.msg), m.time_ns, [p.x, p.y, p.z]))
        elif m.topic in applied_topics:
            kind = applied_topics[m.topic]
            applied[kind].append(_applied_item(bag, m, kind))
        else:
            key = input_key(m.topic, namespace=namespace)
            if key is not None:
                inputs.append((m.time_ns, key, m.msg))
    series = {}
    for name, r in rows.items():
        if r:
            series[name] = Series(
                np.array([x[0] for x in r], dtype=np.int64),
                np.array([x[1] for x in r], dtype=np.int64),
                np.array([x[2] for x in r], dtype=float),
            )
    for items in applied.values():
        items.sort(key=lambda x: x[0])  # stable: the order of arrival within a stamp
    return Recorded(inputs, series, applied, frames)


def _applied_item(bag: Path, m: Any, kind: str) -> tuple[int, Any]:
    """Return (stamp, value) of an applied message, checked as the physics would take it."""
    try:
        if kind == 'parameters':
            stamp = stamp_ns(m.msg.stamp)
            return stamp, (bool(len(m.msg.new_parameters)), parameter_values(m.msg))
        if kind == 'joint_commands':
            value: Any = applied_joints(m.msg)
            check_applied(Applied(value[0], value[1], (0.0, 0.0, 0.0)))
        elif kind == 'base':
            value = base_acceleration(m.msg, frame_id=m.msg.header.frame_id)
            check_applied(Applied((0.0,) * 4, (math.nan,) * 4, (0.0, 0.0, 0.0), value))
        else:
            v = m.msg.vector
            value = (float(v.x), float(v.y), float(v.z))
            check_applied(Applied((0.0,) * 4, (math.nan,) * 4, value))
    except InputError as exc:
        msg = f'{bag}: {m.topic} at {m.time_ns} ns: {exc}'
        raise BagError(msg) from None
    return _stamp(m.msg), value


def check_frame(bag: Path, topic: str, frame: str, frame_id: str, time_ns: int) -> None:
    """Raise BagError unless a reference sample's frame is the simulation's (or empty)."""
    if frame not in ('', frame_id):
        msg_ = (
            f'{bag}: reference {topic!r} at {time_ns} ns is in frame {frame!r}, not the'
            f' simulation frame {frame_id!r}'
        )
        raise BagError(msg_)


def _joint_positions(bag: Path, m: Any) -> list[float]:
    names = list(m.msg.name)
    positions = list(m.msg.position)
    try:
        return [float(positions[names.index(j)]) for j in JOINT_NAMES]
    except (ValueError, IndexError):
        msg = (
            f'{bag}: topic {m.topic!r} at {m.time_ns} ns: joint_states lacks a position of one'
            f' of {", ".join(JOINT_NAMES)} (names {names!r})'
        )
        raise BagError(msg) from None


# The parameters ---------------------------------------------------------------------------


def _resolve_values(bag: Path, files_text: Sequence[tuple[str, str]], params: Sequence[Path],
                    overrides: Sequence[str]) -> dict[str, Any]:
    """Return config.resolve over parameter files given as text (what, text), then params, overrides."""
    with tempfile.TemporaryDirectory() as tmp:
        files: list[Path] = []
        for i, (what, text) in enumerate(files_text):
            path = Path(tmp) / f'recorded{i}.yaml'
            path.write_text(text, encoding='utf-8')
            try:
                config.read_param_file(path)
            except ParameterError as err:
                problem = str(err).removeprefix(f'{path}: ')
                msg = f'{bag}: {what}: {problem}'
                raise BagError(msg) from None
            files.append(path)
        return config.resolve([*files, *params], overrides)


def recorded_parameters(
    bag: Path, custom: dict[str, str], params: Sequence[Path], overrides: Sequence[str]
) -> tuple[dict[str, Any], str]:
    """Return the parameter values recorded in custom_data (then params, overrides) and whence."""
    recorded = custom.get(PARAMS_KEY)
    if recorded is None and not params:
        msg = (
            f'{bag}: no parameters recorded in the bag (custom_data {PARAMS_KEY!r});'
            ' give them with --params FILE'
        )
        raise BagError(msg)
    texts = [] if recorded is None else [(f'recorded parameters (custom_data {PARAMS_KEY!r})', recorded)]
    values = _resolve_values(bag, texts, params, overrides)
    where = (['recorded in the bag'] if recorded is not None else []) + [str(p) for p in params]
    if overrides:
        where.append(f'{len(overrides)} override(s)')
    return values, ', '.join(where)


def first_tick_parameters(
    bag: Path, first: dict[str, Any], params: Sequence[Path], overrides: Sequence[str]
) -> tuple[dict[str, Any], str]:
    """Return the parameters the node sent at its first tick (then params, overrides) and whence."""
    text = config.dump_param_file({k: v for k, v in first.items() if k in config.SPECS})
    values = _resolve_values(bag, [('~/applied/parameters at the first tick', text)], params, overrides)
    where = ['applied at the first tick (~/applied/parameters)'] + [str(p) for p in params]
    if overrides:
        where.append(f'{len(overrides)} override(s)')
    return values, ', '.join(where)


def applied_gap(applied: dict[str, list[tuple[int, Any]]]) -> str:
    """Return why the applied stream cannot be replayed exactly ('' if it can)."""
    if not any(applied.values()):
        return 'no ~/applied/* topics in the bag'
    for kind, items in applied.items():
        name = APPLIED[kind].name
        if APPLIED[kind].optional:  # sent where it changes from its default: none, or from any tick
            continue
        if not items:
            return f'no {name} in the bag'
        first = items[0]
        if first[0] != 0 or (kind == 'parameters' and not first[1][0]):
            return f'{name} starts at {first[0] * 1e-9:.9g} s, not at the first tick (recorded late?)'
    return ''


def run_parameters(bag: Path, info: Any, recorded: Recorded, params: Sequence[Path],
                   overrides: Sequence[str]) -> tuple[dict[str, Any], str]:
    """Return the parameters of a recorded run at its start and whence: applied at its first tick, else recorded."""
    if not applied_gap(recorded.applied):
        return first_tick_parameters(bag, recorded.applied['parameters'][0][1][1], params, overrides)
    return recorded_parameters(bag, info.custom_data, params, overrides)
