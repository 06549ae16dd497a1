"""The simulator's ROS interface: its topics and message types, and the conversions to and from them.

Messages are rosbags message objects of the Jazzy typestore. The offline simulator writes them to
bags and the node publishes their CDR bytes, so both speak through these functions alone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from .. import stamps
from ..core import JOINT_NAMES, Applied, InputError, Simulation
from ..core.schema import ROS_TYPES
from .typestore import jazzy_typestore

TYPESTORE = jazzy_typestore()
_T = TYPESTORE.types


class Topic(NamedTuple):
    """A topic of the interface."""

    name: str
    """Name relative to the node's namespace ('~/' for the node's private names)."""
    msgtype: str
    qos: str
    """'sensor' (best effort, depth 5), 'command' (reliable, depth 10), 'output' (reliable, depth
    10) or 'applied' (reliable, transient local, depth APPLIED_DEPTH)."""
    meaning: str = ''
    """What it carries, for the interface table (docs/interface.md)."""
    optional: bool = False
    """A feature that is off unless used (the moving base): a bag holds its topic only when it carries messages."""


INPUTS: dict[str, Topic] = {
    'wind_speed': Topic('wind/speed', 'std_msgs/msg/Float64', 'sensor',
                        'wind speed at the anemometer, m/s, towards `wind.direction`'),
    'wind_velocity': Topic('wind/velocity', 'geometry_msgs/msg/Vector3Stamped', 'sensor',
                           'wind vector at the anemometer, m/s, in `frame_id` (an empty frame_id is taken as it)'),
    'joint_commands': Topic('joint_commands', 'sensor_msgs/msg/JointState', 'command',
                            'any of slew, telescope, luff, winch: a velocity entry commands velocity, a position '
                            'entry sets a target (NaN: not commanded); one entry per name, or packed as '
                            'ros2_control writes them (`joints.<name>.command_interface`)'),
    'commands': Topic('~/commands', 'std_msgs/msg/Float64MultiArray', 'command',
                      'four entries in joint order, velocity or position per `command_interface`'),
    'base_acceleration': Topic('base/acceleration', 'geometry_msgs/msg/AccelStamped', 'command',
                               "the crane base's acceleration, m/s^2, in `frame_id` (an empty frame_id is taken "
                               'as it), held until the next; the angular part must be 0 (roll and pitch come from '
                               'the `base.*` sea state)', optional=True),
}

class Part(NamedTuple):
    """One part of an output message's CDR layout, in order (cdr.py builds the bytes from them).

    kind 'header': the stamp and a frame id (arg 'frame_id', or '' for none); 'string': a frame id
    (arg 'load_frame_id'); 'strings': constant strings (arg); 'uint32': constant uint32 numbers
    (arg); 'doubles': a run of numbers, each a
    column (arg); 'sequence': the same with its uint32 length before it; 'zeros': arg doubles of 0.0;
    'constants': constant doubles (arg).
    A column is a field of the TICK record (core/snapshot.py) taken whole, a (field, index) for
    one of its numbers, or ZERO.
    """

    kind: str
    arg: Any


ZERO = 0.0
"""In a run of doubles: a number that is always 0.0."""
HEADER = Part('header', 'frame_id')
XYZW = (('orientation', 1), ('orientation', 2), ('orientation', 3), ('orientation', 0))
"""The orientation as geometry_msgs/Quaternion orders it (the record holds w, x, y, z)."""


def doubles(*columns: Any) -> Part:
    """Return a run of doubles of these columns."""
    return Part('doubles', columns)


def sequence(*columns: Any) -> Part:
    """Return a sequence of doubles of these columns (a uint32 length, then the run)."""
    return Part('sequence', columns)


def zeros(n: int) -> Part:
    """Return n doubles that are always 0.0."""
    return Part('zeros', n)


def constants(*values: float) -> Part:
    """Return doubles that are always these values."""
    return Part('constants', tuple(float(v) for v in values))


IDENTITY = constants(0.0, 0.0, 0.0, 1.0)
"""The identity rotation as geometry_msgs/Quaternion orders it (x, y, z, w)."""


class Output(NamedTuple):
    """An output of the node: its topic, type, QoS, meaning and CDR layout, in one record."""

    name: str
    """Name relative to the node's namespace."""
    msgtype: str
    qos: str
    """As Topic.qos."""
    meaning: str
    """What it carries, for the interface table (docs/interface.md)."""
    layout: tuple[Part, ...]
    """The message's CDR layout, with the record fields each number comes from."""


OUTPUTS: dict[str, Output] = {
    'pose': Output('load/pose', 'geometry_msgs/msg/PoseStamped', 'output',
                   "the load's centre of mass and orientation, in `frame_id`",
                   (HEADER, doubles('position', *XYZW))),
    'odom': Output('load/odom', 'nav_msgs/msg/Odometry', 'output',
                   "the same with the twist in the load's frame (`load_frame_id`)",
                   (HEADER, Part('string', 'load_frame_id'), doubles('position', *XYZW), zeros(36),
                    doubles('body_velocity', 'angular_velocity'), zeros(36))),
    'bryant_angles': Output('load/bryant_angles', 'geometry_msgs/msg/Vector3Stamped', 'output',
                            'Bryant angles (psi, theta, phi), rad', (HEADER, doubles('bryant_angles'))),
    'tension': Output('rope/tension', 'geometry_msgs/msg/WrenchStamped', 'output',
                      "the rope's force at its lower end (on the load; on the hook block with `hook.mass` > 0), "
                      'world frame, N', (HEADER, doubles('rope_force'), zeros(3))),
    'joint_states': Output('joint_states', 'sensor_msgs/msg/JointState', 'output',
                           'joint positions and velocities; the winch effort is the tension',
                           (Part('header', ''), Part('strings', JOINT_NAMES), sequence('joint_positions'),
                            sequence('joint_velocities'), sequence(ZERO, ZERO, ZERO, 'tension'))),
    'boom_tip': Output('crane/boom_tip', 'geometry_msgs/msg/PointStamped', 'output', "the rope's upper end",
                       (HEADER, doubles('boom_tip'))),
    'wind': Output('load/wind', 'geometry_msgs/msg/Vector3Stamped', 'output',
                   'the wind at the load (after the height profile)', (HEADER, doubles('wind'))),
    'wind_force': Output('load/wind_force', 'geometry_msgs/msg/WrenchStamped', 'output', 'the wind force of eq. 14, N',
                         (HEADER, doubles('wind_force'), zeros(3))),
    'effective_area': Output('load/effective_area', 'std_msgs/msg/Float64', 'output',
                             'the area of eq. 15 across the wind, m^2', (doubles('effective_area'),)),
}
"""Every output, one record each: adding an output is one entry here (and, for a new quantity, its field in
core/snapshot.py's record, filled by core/kernel.py)."""

STABILITY_OUTPUTS: dict[str, Output] = {
    'outrigger_reactions': Output(
        'crane/outrigger_reactions', 'std_msgs/msg/Float64MultiArray', 'output',
        "with `stability.enabled`: the outrigger pads' reactions, N, in the order of `stability.pads.x` "
        '(0: lifted off); one dimension labelled pads',
        (Part('strings', ('pads',)), Part('uint32', (4, 4, 0)), sequence('outrigger_reactions'))),
    'tipping_margin': Output('crane/tipping_margin', 'std_msgs/msg/Float64', 'output',
                             'with `stability.enabled`: the tipping margin, stabilising over overturning moment '
                             'about the critical tipping line (1: tipping)',
                             (doubles('tipping_margin'),)),
}
"""The outputs of the outrigger reactions and the tipping margin (core/stability.py): only with
``stability.enabled`` (outputs()), so that a run without it has the outputs of OUTPUTS alone."""


HOOK_OUTPUTS: dict[str, Output] = {
    'hook_pose': Output('hook/pose', 'geometry_msgs/msg/PoseStamped', 'output',
                        "with `hook.mass` > 0: the hook block's position, in `frame_id`; the orientation is "
                        "the identity (a point mass has none: its frame has the world's axes)",
                        (HEADER, doubles('hook_position'), IDENTITY)),
    'sling_tension': Output('sling/tension', 'geometry_msgs/msg/WrenchStamped', 'output',
                            "with `hook.mass` > 0: the sling's force on the load, world frame, N (as "
                            "`rope/tension` is the rope's; its norm is the sling tension)",
                            (HEADER, doubles('sling_force'), zeros(3))),
}
"""The outputs of the hook block (core/hook.py): only with ``hook.mass`` > 0 (outputs()), so that a run
without one has the outputs it had."""


def outputs(values: Mapping[str, Any]) -> dict[str, Output]:
    """Return the outputs a run with these parameter values has: OUTPUTS, then those it turns on.

    The outrigger outputs (STABILITY_OUTPUTS) with ``stability.enabled``, then the hook block's
    (HOOK_OUTPUTS) with ``hook.mass`` > 0.
    """
    stability = bool(values.get('stability.enabled', False))
    hook = float(values.get('hook.mass', 0.0)) > 0.0
    if not (stability or hook):
        return OUTPUTS
    return {**OUTPUTS, **(STABILITY_OUTPUTS if stability else {}), **(HOOK_OUTPUTS if hook else {})}


APPLIED: dict[str, Topic] = {
    'joint_commands': Topic('~/applied/joint_commands', 'sensor_msgs/msg/JointState', 'applied',
                            'per joint the velocity command (after clamping and the dead-man timeout) or the '
                            'position target in force, NaN for the other'),
    'wind': Topic('~/applied/wind', 'geometry_msgs/msg/Vector3Stamped', 'applied',
                  'the wind fed to the physics: after fusion and the stale policy, before the height profile'),
    'parameters': Topic('~/applied/parameters', 'rcl_interfaces/msg/ParameterEvent', 'applied',
                        'every parameter at the first tick (but a quiet one at its default), then each runtime change '
                        'at the tick that takes it'),
    'base': Topic('~/applied/base_acceleration', 'geometry_msgs/msg/AccelStamped', 'applied',
                  'the base acceleration fed to the physics, at each tick at which it changes (none while the '
                  'base has not moved: (0, 0, 0))', optional=True),
}
"""What the node applied, sent at each tick at which it changes, stamped with that tick's start.

``joint_commands``: per joint the velocity command (after clamping and the dead-man timeout; 0
while none acts) or the position target, the other NaN (core.Applied). ``wind``: the wind the
physics takes, after the fusion of anemometers and the stale policy, before the height profile.
``parameters``: at the first tick every parameter (``new_parameters``; a quiet one at its default
left out, core.schema.ParamSpec.quiet), then at each tick that
takes a runtime change the changed ones (``changed_parameters``). ``base``: the base acceleration
(core.Applied.base), sent only where it changes from (0, 0, 0) before it: a run on a base that
stands still sends none. Transient local, so that a
recorder that joins late still receives the history from the first tick."""

APPLIED_DEPTH = 1000
"""History kept for late subscribers of the APPLIED topics (changes, not ticks)."""


def resolve(name: str, *, namespace: str = '/', node: str = 'crane_wind_sim') -> str:
    """Return the absolute name of a topic as the node in namespace sees it."""
    ns = '/' + namespace.strip('/')
    if name.startswith('~/'):
        return f'{ns.rstrip("/")}/{node}/{name[2:]}'
    if name.startswith('/'):
        return name
    return f'{ns.rstrip("/")}/{name}'


def input_topics(*, namespace: str = '/') -> dict[str, str]:
    """Return absolute input topic -> message type."""
    return {resolve(t.name, namespace=namespace): t.msgtype for t in INPUTS.values()}


def input_key(topic: str, *, namespace: str = '/') -> str | None:
    """Return the INPUTS key of an absolute topic name, or None."""
    for key, t in INPUTS.items():
        if resolve(t.name, namespace=namespace) == topic:
            return key
    return None


# Message helpers --------------------------------------------------------------------------


def _header(time_ns: int, frame_id: str) -> Any:
    stamp = stamps.stamp(time_ns, _T['builtin_interfaces/msg/Time'])
    return _T['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id)


def _vector3(v: Sequence[float]) -> Any:
    return _T['geometry_msgs/msg/Vector3'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


# What the node applied -------------------------------------------------------------------


def applied_messages(applied: Applied, time_ns: int, *, frame_id: str = 'world') -> tuple[Any, Any]:
    """Return the APPLIED joint_commands and wind messages of what a tick starting at time_ns takes."""
    joints = _T['sensor_msgs/msg/JointState'](
        header=_header(time_ns, ''),
        name=list(JOINT_NAMES),
        position=np.array(applied.position, dtype=np.float64),
        velocity=np.array(applied.velocity, dtype=np.float64),
        effort=np.array([], dtype=np.float64),
    )
    wind = _T['geometry_msgs/msg/Vector3Stamped'](header=_header(time_ns, frame_id), vector=_vector3(applied.wind))
    return joints, wind


def applied_base_message(applied: Applied, time_ns: int, *, frame_id: str = 'world') -> Any:
    """Return the APPLIED base message (geometry_msgs/AccelStamped) of what a tick starting at time_ns takes."""
    accel = _T['geometry_msgs/msg/Accel'](linear=_vector3(applied.base), angular=_vector3((0.0, 0.0, 0.0)))
    return _T['geometry_msgs/msg/AccelStamped'](header=_header(time_ns, frame_id), accel=accel)


def base_acceleration(msg: Any, *, frame_id: str = 'world') -> tuple[float, float, float]:
    """Return the linear acceleration of an AccelStamped of the base, world frame, m/s^2.

    Raises:
        InputError: It is in another frame than frame_id ('' is taken as it) or has an angular part.
    """
    frame = msg.header.frame_id
    if frame not in ('', frame_id):
        text = f'base acceleration in frame {frame!r}; expected {frame_id!r}'
        raise InputError(text)
    a, w = msg.accel.linear, msg.accel.angular
    if w.x != 0.0 or w.y != 0.0 or w.z != 0.0:
        text = (f'base acceleration has an angular part {[w.x, w.y, w.z]!r}; it must be 0 '
                '(roll and pitch come from the base.* sea state and tilt)')
        raise InputError(text)
    return (float(a.x), float(a.y), float(a.z))


def applied_joints(msg: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Return (velocity, position) in joint order from an APPLIED joint_commands message.

    Raises:
        InputError: It does not name each joint once with one velocity and one position.
    """
    names = list(msg.name)
    if sorted(names) != sorted(JOINT_NAMES) or len(msg.position) != len(names) or len(msg.velocity) != len(names):
        text = (
            f'applied joint_commands must name {", ".join(JOINT_NAMES)} once each with a position and'
            f' a velocity, got names {names!r}, {len(msg.position)} positions, {len(msg.velocity)} velocities'
        )
        raise InputError(text)
    order = [names.index(j) for j in JOINT_NAMES]
    return tuple(float(msg.velocity[i]) for i in order), tuple(float(msg.position[i]) for i in order)


_PARAMETER_FIELDS = {code: f'{kind}_value' for kind, code in ROS_TYPES.items() if kind != 'byte_array'}
"""ParameterValue's field of each type code (a byte array is no simulator parameter's)."""


def _parameter_value(kind: str, value: Any) -> Any:
    code = ROS_TYPES[kind]
    fields: dict[str, Any] = {
        'bool_value': False, 'integer_value': 0, 'double_value': 0.0, 'string_value': '',
        'byte_array_value': np.array([], dtype=np.uint8), 'bool_array_value': np.array([], dtype=np.bool_),
        'integer_array_value': np.array([], dtype=np.int64),
        'double_array_value': np.array([], dtype=np.float64), 'string_array_value': [],
    }
    field = _PARAMETER_FIELDS[code]
    if kind == 'double_array':
        fields[field] = np.array(value, dtype=np.float64)
    elif kind == 'string_array':
        fields[field] = [str(v) for v in value]
    else:
        fields[field] = value
    return _T['rcl_interfaces/msg/ParameterValue'](type=code, **fields)


def parameter_event(
    time_ns: int, node: str, values: dict[str, tuple[str, Any]], *, first: bool
) -> Any:
    """Return an APPLIED parameters message (rcl_interfaces/ParameterEvent) stamped in sim time.

    Args:
        time_ns: Start of the tick that first takes the values, sim time.
        node: The node's fully qualified name.
        values: Name -> (kind as in config.ParamSpec, value).
        first: Every parameter at the first tick (new_parameters), else changes (changed_parameters).
    """
    params = [
        _T['rcl_interfaces/msg/Parameter'](name=name, value=_parameter_value(kind, value))
        for name, (kind, value) in values.items()
    ]
    stamp = stamps.stamp(time_ns, _T['builtin_interfaces/msg/Time'])
    return _T['rcl_interfaces/msg/ParameterEvent'](
        stamp=stamp, node=node, new_parameters=params if first else [],
        changed_parameters=[] if first else params, deleted_parameters=[],
    )


def parameter_values(msg: Any) -> dict[str, Any]:
    """Return name -> value (arrays as lists) of a ParameterEvent's new and changed parameters.

    Raises:
        InputError: A parameter of a type the simulator has none of (unset, byte array).
    """
    out: dict[str, Any] = {}
    for p in [*msg.new_parameters, *msg.changed_parameters]:
        field = _PARAMETER_FIELDS.get(int(p.value.type))
        if field is None:
            text = f'parameter {p.name!r} has type {int(p.value.type)}, which no simulator parameter has'
            raise InputError(text)
        value = getattr(p.value, field)
        out[p.name] = [v.item() if hasattr(v, 'item') else v for v in value] if field.endswith('array_value') else value
    return out


def serialize(msg: Any) -> bytes:
    """Return the CDR bytes of a message."""
    return bytes(TYPESTORE.serialize_cdr(msg, msg.__msgtype__))


def deserialize(data: bytes, msgtype: str) -> Any:
    """Return the message of CDR bytes.

    Raises:
        InputError: The bytes are not a message of that type.
    """
    try:
        return TYPESTORE.deserialize_cdr(data, msgtype)
    except Exception as exc:  # noqa: BLE001 - rosbags raises assorted errors on malformed CDR
        msg = f'malformed {msgtype} message ({len(data)} bytes): {exc}'
        raise InputError(msg) from None


# Inputs -------------------------------------------------------------------------------------


def _finite_list(values: Any) -> list[float]:
    if isinstance(values, np.ndarray) and values.dtype == np.float64:
        return values.tolist()  # type: ignore[no-any-return]  # the same floats, at a fraction of the cost
    return [float(v) for v in values]


def apply_input(
    sim: Simulation,
    key: str,
    msg: Any,
    *,
    command_interface: str = 'velocity',
    joint_interfaces: Mapping[str, str] | None = None,
    frame_id: str = 'world',
) -> list[str]:
    """Apply an input message to the simulation.

    Args:
        sim: The simulation.
        key: INPUTS key of the topic it came on.
        msg: The message (rosbags object).
        command_interface: Meaning of ~/commands entries, 'velocity' or 'position'.
        joint_interfaces: Joint name -> its declared command interface (command_interfaces()), by
            which packed joint_commands arrays are read; None: every joint by velocity.
        frame_id: The world frame; a wind vector in another frame is refused.

    Returns:
        Warnings (commands clamped to the limits), empty if none.

    Raises:
        InputError: The message is invalid; nothing of it was applied.
    """
    if key == 'wind_speed':
        sim.set_wind_speed(msg.data)
        return []
    if key == 'wind_velocity':
        frame = msg.header.frame_id
        if frame not in ('', frame_id):
            text = f'wind velocity in frame {frame!r}; expected {frame_id!r}'
            raise InputError(text)
        v = msg.vector
        sim.set_wind((v.x, v.y, v.z))
        return []
    if key == 'joint_commands':
        return _apply_joint_state(sim, msg, joint_interfaces)
    if key == 'base_acceleration':
        sim.set_base_acceleration(base_acceleration(msg, frame_id=frame_id))
        return []
    if key == 'commands':
        data = _finite_list(msg.data)
        if len(data) != len(JOINT_NAMES):
            text = (
                f'~/commands has {len(data)} entries, expected {len(JOINT_NAMES)} '
                f'({", ".join(JOINT_NAMES)})'
            )
            raise InputError(text)
        for name, value in zip(JOINT_NAMES, data):
            if not math.isfinite(value):
                text = f'~/commands {name} {command_interface} is not finite: {value!r}'
                raise InputError(text)
        return [w for name, value in zip(JOINT_NAMES, data) for w in command_joint(sim, name, command_interface, value)]
    text = f'unknown input {key!r}'
    raise InputError(text)


def command_joint(sim: Simulation, name: str, mode: str, value: float) -> list[str]:
    """Command a joint ('velocity' or 'position'); return the warning if it was clamped to its limits."""
    if mode == 'velocity':
        got = sim.command_velocity(name, value)
    else:
        got = sim.command_position(name, value)
    if got != value:
        return [f'{name} {mode} command {value:.6g} clamped to {got:.6g}']
    return []


COMMAND_INTERFACES = ('velocity', 'position')
"""What a joint's commands may be: the ros2_control command interface names the node takes."""


def command_interfaces(values: Mapping[str, Any]) -> dict[str, str]:
    """Return joint name -> its declared command interface (``joints.<name>.command_interface``)."""
    return {name: values.get(f'joints.{name}.command_interface', 'velocity') for name in JOINT_NAMES}


def _unpacked(names: list[str], pos: list[float], vel: list[float],
              interfaces: Mapping[str, str]) -> tuple[list[float], list[float]]:
    """Return per-name position and velocity arrays (NaN: not commanded) of a joint_commands message.

    A message holds either one entry per name in each array it fills, or, as ros2_control's
    JointStateTopicSystem writes it, each array packed: the commands of the named joints that declare
    that interface, in the order of the names.
    """
    if all(not arr or len(arr) == len(names) for arr in (pos, vel)):
        return pos, vel
    want = {kind: [n for n in names if interfaces[n] == kind] for kind in COMMAND_INTERFACES}
    if len(pos) == len(want['position']) and len(vel) == len(want['velocity']):
        given = {'position': iter(pos), 'velocity': iter(vel)}
        out = {kind: [math.nan] * len(names) for kind in COMMAND_INTERFACES}
        for i, name in enumerate(names):
            out[interfaces[name]][i] = next(given[interfaces[name]])
        return out['position'], out['velocity']
    declared = ', '.join(f'{n} {interfaces[n]}' for n in names)
    text = (f'joint_commands has {len(names)} names but {len(pos)} position and {len(vel)} velocity entries, '
            f'neither one per name nor packed by the declared command interfaces ({declared}): '
            f'set joints.<name>.command_interface to the interface each joint is commanded by')
    raise InputError(text)


def _apply_joint_state(sim: Simulation, msg: Any, interfaces: Mapping[str, str] | None = None) -> list[str]:
    names = list(msg.name)
    pos = _finite_list(msg.position)
    vel = _finite_list(msg.velocity)
    if not names:
        text = 'joint_commands names no joint'
        raise InputError(text)
    unknown = [n for n in names if n not in JOINT_NAMES]
    if unknown:
        text = f'joint_commands names unknown joint(s) {unknown!r} (known: {", ".join(JOINT_NAMES)})'
        raise InputError(text)
    if len(set(names)) != len(names):
        text = f'joint_commands names a joint twice: {names!r}'
        raise InputError(text)
    pos, vel = _unpacked(names, pos, vel, interfaces if interfaces is not None else command_interfaces({}))
    if not pos and vel and all(map(math.isfinite, vel)):  # velocities only, all given: what a controller sends
        return [w for name, v in zip(names, vel) for w in command_joint(sim, name, 'velocity', v)]
    plan: list[tuple[str, str, float]] = []
    for i, name in enumerate(names):
        p = pos[i] if pos else math.nan
        v = vel[i] if vel else math.nan
        if math.isinf(p) or math.isinf(v):
            text = f'joint_commands {name} is infinite (position {p!r}, velocity {v!r})'
            raise InputError(text)
        if math.isfinite(v) and math.isfinite(p):
            text = f'joint_commands {name} has both a position and a velocity; give one, NaN for the other'
            raise InputError(text)
        if math.isfinite(v):
            plan.append((name, 'velocity', v))
        elif math.isfinite(p):
            plan.append((name, 'position', p))
    if not plan:  # ros2_control sends NaN for the joints no active controller claims
        text = f'joint_commands {", ".join(names)}: neither a finite position nor a finite velocity'
        raise InputError(text)
    return [w for name, mode, value in plan for w in command_joint(sim, name, mode, value)]
