"""The simulator's coordinate frames as TF transforms (tf2_msgs/msg/TFMessage), without ROS.

    parent         child              where                                changes
    frame_id       boom_tip_frame_id  the boom tip (the rope's upper end);   every tick (/tf)
                                      z up, x along the jib's horizontal
                                      direction (turned by the slew angle)
    frame_id       load_frame_id      the load's centre of mass, axes along  every tick (/tf)
                                      the box's edges a, b, c (body frame)
    load_frame_id  hook_frame_id      the hook point, load.hook_offset in    never (/tf_static)
                                      the body frame, axes the load's

A transform is (x, y, z, qx, qy, qz, qw): the child's origin in the parent's frame and the
rotation from the child's axes to the parent's, in the order of geometry_msgs/Transform. The
node publishes them packed by cdr.TfEncoder; tf_message() builds the same message as a rosbags
object (bags, tests).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

from .. import config, stamps
from ..core import ParameterError, Snapshot
from .interface import TYPESTORE

Transform = tuple[float, float, float, float, float, float, float]

_T = TYPESTORE.types

TF_TOPIC = '/tf'
TF_STATIC_TOPIC = '/tf_static'
TF_MSGTYPE = 'tf2_msgs/msg/TFMessage'


class Frames(NamedTuple):
    """The frame ids of the transforms."""

    world: str = 'world'
    boom_tip: str = 'boom_tip'
    load: str = 'load'
    hook: str = 'hook'

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> Frames:
        """Return the frame ids of flat parameter values (defaults fill gaps).

        Raises:
            ParameterError: A frame id is empty or starts with '/', or two are the same.
        """
        v = {**config.defaults(), **values}
        names = ('frame_id', 'boom_tip_frame_id', 'load_frame_id', 'hook_frame_id')
        for name in names:
            if not v[name] or v[name].startswith('/'):
                msg = f'parameter {name!r} must be a TF frame id (not empty, no leading /), got {v[name]!r}'
                raise ParameterError(msg)
        ids = [v[name] for name in names]
        if len(set(ids)) < len(ids):
            msg = f'the TF frames {", ".join(f"{n} = {i!r}" for n, i in zip(names, ids))} must differ'
            raise ParameterError(msg)
        return cls(*ids)

    def dynamic(self, *, boom_tip: bool = True) -> tuple[tuple[str, str], ...]:
        """Return the (parent, child) pairs of /tf, in the order of dynamic_transforms().

        boom_tip False: the load's alone (a robot_state_publisher gives the crane's frames).
        """
        pairs = ((self.world, self.boom_tip), (self.world, self.load))
        return pairs if boom_tip else pairs[1:]

    def static(self) -> tuple[tuple[str, str], ...]:
        """Return the (parent, child) pairs of /tf_static, in the order of static_transforms()."""
        return ((self.load, self.hook),)


def yaw(angle: float) -> tuple[float, float, float, float]:
    """Return the quaternion (qx, qy, qz, qw) of a rotation by angle (rad) about z."""
    return (0.0, 0.0, math.sin(0.5 * angle), math.cos(0.5 * angle))


def dynamic_transforms(snap: Snapshot) -> tuple[Transform, Transform]:
    """Return the transforms of /tf at a snapshot: world -> boom tip, world -> load."""
    w, x, y, z = snap.orientation
    tip = (*snap.boom_tip, *yaw(snap.joint_positions[0]))
    load = (*snap.position, x, y, z, w)
    return tip, load  # type: ignore[return-value]


def static_transforms(hook_offset: Sequence[float]) -> tuple[Transform]:
    """Return the transforms of /tf_static: load -> hook, at hook_offset (body frame, m)."""
    hx, hy, hz = (float(v) for v in hook_offset)
    return ((hx, hy, hz, 0.0, 0.0, 0.0, 1.0),)


def tf_message(time_ns: int, frames: Sequence[tuple[str, str]], transforms: Sequence[Sequence[float]]) -> Any:
    """Return a tf2_msgs/msg/TFMessage (rosbags object) of transforms, each stamped time_ns."""
    stamp = stamps.stamp(time_ns, _T['builtin_interfaces/msg/Time'])
    out = []
    for (parent, child), t in zip(frames, transforms, strict=True):
        x, y, z, qx, qy, qz, qw = (float(v) for v in t)
        out.append(_T['geometry_msgs/msg/TransformStamped'](
            header=_T['std_msgs/msg/Header'](stamp=stamp, frame_id=parent),
            child_frame_id=child,
            transform=_T['geometry_msgs/msg/Transform'](
                translation=_T['geometry_msgs/msg/Vector3'](x=x, y=y, z=z),
                rotation=_T['geometry_msgs/msg/Quaternion'](x=qx, y=qy, z=qz, w=qw),
            ),
        ))
    return _T[TF_MSGTYPE](transforms=out)
