"""The outputs written out as rosbags message objects field by field, from the message definitions.

An independent description of what each output holds, to hold the one layout of
interface.OUTPUTS and cdr.py to: cdr's bytes must be what rosbags serialises of these.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from crane_wind_sim.core import JOINT_NAMES, Snapshot
from crane_wind_sim.core.rotation import quat_to_matrix
from crane_wind_sim.messages.interface import TYPESTORE

_T = TYPESTORE.types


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


def reference_messages(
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


