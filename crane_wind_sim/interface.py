"""The simulator's ROS interface: its topics and message types, and the conversions to and from them.

Messages are rosbags message objects of the Jazzy typestore. The offline simulator writes them to
bags and the node publishes their CDR bytes, so both speak through these functions alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from .bag.typestore import jazzy_typestore

from .core import JOINT_NAMES, InputError, Simulation, Snapshot
from .core.rotation import quat_to_matrix

TYPESTORE = jazzy_typestore()
_T = TYPESTORE.types


class Topic(NamedTuple):
    """A topic of the interface."""

    name: str
    """Name relative to the node's namespace ('~/' for the node's private names)."""
    msgtype: str
    qos: str
    """'sensor' (best effort, depth 5), 'command' (reliable, depth 10) or 'output' (reliable, depth 10)."""


INPUTS: dict[str, Topic] = {
    'wind_speed': Topic('wind/speed', 'std_msgs/msg/Float64', 'sensor'),
    'wind_velocity': Topic('wind/velocity', 'geometry_msgs/msg/Vector3Stamped', 'sensor'),
    'joint_commands': Topic('joint_commands', 'sensor_msgs/msg/JointState', 'command'),
    'commands': Topic('~/commands', 'std_msgs/msg/Float64MultiArray', 'command'),
}

OUTPUTS: dict[str, Topic] = {
    'pose': Topic('load/pose', 'geometry_msgs/msg/PoseStamped', 'output'),
    'odom': Topic('load/odom', 'nav_msgs/msg/Odometry', 'output'),
    'bryant_angles': Topic('load/bryant_angles', 'geometry_msgs/msg/Vector3Stamped', 'output'),
    'tension': Topic('rope/tension', 'geometry_msgs/msg/WrenchStamped', 'output'),
    'joint_states': Topic('joint_states', 'sensor_msgs/msg/JointState', 'output'),
    'boom_tip': Topic('crane/boom_tip', 'geometry_msgs/msg/PointStamped', 'output'),
    'wind': Topic('load/wind', 'geometry_msgs/msg/Vector3Stamped', 'output'),
    'wind_force': Topic('load/wind_force', 'geometry_msgs/msg/WrenchStamped', 'output'),
    'effective_area': Topic('load/effective_area', 'std_msgs/msg/Float64', 'output'),
}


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


# Outputs ------------------------------------------------------------------------------------


def _header(time_ns: int, frame_id: str) -> Any:
    stamp = _T['builtin_interfaces/msg/Time'](sec=time_ns // 1_000_000_000, nanosec=time_ns % 1_000_000_000)
    return _T['std_msgs/msg/Header'](stamp=stamp, frame_id=frame_id)


def _vector3(v: Sequence[float]) -> Any:
    return _T['geometry_msgs/msg/Vector3'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _point(v: Sequence[float]) -> Any:
    return _T['geometry_msgs/msg/Point'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _pose(snap: Snapshot) -> Any:
    w, x, y, z = snap.orientation
    return _T['geometry_msgs/msg/Pose'](
        position=_point(snap.position),
        orientation=_T['geometry_msgs/msg/Quaternion'](x=x, y=y, z=z, w=w),
    )


def _wrench(force: Sequence[float]) -> Any:
    return _T['geometry_msgs/msg/Wrench'](force=_vector3(force), torque=_vector3((0.0, 0.0, 0.0)))


def _zero_covariance() -> np.ndarray:
    return np.zeros(36, dtype=np.float64)


def body_velocity(snap: Snapshot) -> tuple[float, float, float]:
    """Return the load's velocity in its own frame (the odometry's twist), m/s."""
    r = quat_to_matrix(snap.orientation)
    v = snap.velocity
    return (
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    )


def output_messages(
    snap: Snapshot, *, frame_id: str = 'world', load_frame_id: str = 'load'
) -> dict[str, Any]:
    """Return the output messages of a snapshot, keyed as OUTPUTS, stamped with its sim time.

    Args:
        snap: What the simulation shows.
        frame_id: Frame of world-frame quantities.
        load_frame_id: The load's frame (child frame of the odometry; its twist is in it).

    Returns:
        OUTPUTS key -> rosbags message object.
    """
    t = snap.time_ns
    head = _header(t, frame_id)
    v_body = body_velocity(snap)
    pose = _pose(snap)
    odom = _T['nav_msgs/msg/Odometry'](
        header=head,
        child_frame_id=load_frame_id,
        pose=_T['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=_zero_covariance()),
        twist=_T['geometry_msgs/msg/TwistWithCovariance'](
            twist=_T['geometry_msgs/msg/Twist'](
                linear=_vector3(v_body), angular=_vector3(snap.angular_velocity)
            ),
            covariance=_zero_covariance(),
        ),
    )
    joints = _T['sensor_msgs/msg/JointState'](
        header=_header(t, ''),
        name=list(JOINT_NAMES),
        position=np.array(snap.joint_positions, dtype=np.float64),
        velocity=np.array(snap.joint_velocities, dtype=np.float64),
        effort=np.array([0.0, 0.0, 0.0, snap.tension], dtype=np.float64),
    )
    return {
        'pose': _T['geometry_msgs/msg/PoseStamped'](header=head, pose=pose),
        'odom': odom,
        'bryant_angles': _T['geometry_msgs/msg/Vector3Stamped'](header=head, vector=_vector3(snap.bryant_angles)),
        'tension': _T['geometry_msgs/msg/WrenchStamped'](header=head, wrench=_wrench(snap.rope_force)),
        'joint_states': joints,
        'boom_tip': _T['geometry_msgs/msg/PointStamped'](header=head, point=_point(snap.boom_tip)),
        'wind': _T['geometry_msgs/msg/Vector3Stamped'](header=head, vector=_vector3(snap.wind)),
        'wind_force': _T['geometry_msgs/msg/WrenchStamped'](header=head, wrench=_wrench(snap.wind_force)),
        'effective_area': _T['std_msgs/msg/Float64'](data=float(snap.effective_area)),
    }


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
    except Exception as exc:  # rosbags raises assorted errors on malformed CDR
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
    frame_id: str = 'world',
) -> list[str]:
    """Apply an input message to the simulation.

    Args:
        sim: The simulation.
        key: INPUTS key of the topic it came on.
        msg: The message (rosbags object).
        command_interface: Meaning of ~/commands entries, 'velocity' or 'position'.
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
        return _apply_joint_state(sim, msg)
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
        return [w for name, value in zip(JOINT_NAMES, data) for w in _command(sim, name, command_interface, value)]
    text = f'unknown input {key!r}'
    raise InputError(text)


def _command(sim: Simulation, name: str, mode: str, value: float) -> list[str]:
    if mode == 'velocity':
        got = sim.command_velocity(name, value)
    else:
        got = sim.command_position(name, value)
    if got != value:
        return [f'{name} {mode} command {value:.6g} clamped to {got:.6g}']
    return []


def _apply_joint_state(sim: Simulation, msg: Any) -> list[str]:
    names = list(msg.name)
    pos = _finite_list(msg.position)
    vel = _finite_list(msg.velocity)
    if not names:
        text = 'joint_commands names no joint'
        raise InputError(text)
    for label, arr in (('position', pos), ('velocity', vel)):
        if arr and len(arr) != len(names):
            text = f'joint_commands has {len(names)} names but {len(arr)} {label} entries'
            raise InputError(text)
    unknown = [n for n in names if n not in JOINT_NAMES]
    if unknown:
        text = f'joint_commands names unknown joint(s) {unknown!r} (known: {", ".join(JOINT_NAMES)})'
        raise InputError(text)
    if len(set(names)) != len(names):
        text = f'joint_commands names a joint twice: {names!r}'
        raise InputError(text)
    if not pos and vel and all(map(math.isfinite, vel)):  # velocities only, all given: what a controller sends
        return [w for name, v in zip(names, vel) for w in _command(sim, name, 'velocity', v)]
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
        else:
            text = f'joint_commands {name} has neither a finite position nor a finite velocity'
            raise InputError(text)
    return [w for name, mode, value in plan for w in _command(sim, name, mode, value)]
