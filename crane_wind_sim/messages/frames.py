"""The simulator's coordinate frames as TF transforms (tf2_msgs/msg/TFMessage), without ROS.

    parent         child              where                                changes
    frame_id       boom_tip_frame_id  the boom tip (the rope's upper end);   every tick (/tf)
                                      z up, x along the jib's horizontal
                                      direction (turned by the slew angle)
    frame_id       load_frame_id      the load's centre of mass, axes along  every tick (/tf)
                                      the box's edges a, b, c (body frame)
    load_frame_id  hook_frame_id      the hook point, load.hook_offset in    never (/tf_static)
                                      the body frame, axes the load's

With a hook block (hook.mass > 0) the load hangs from it and the chain is boom tip -> hook block
-> load, the load's parent the hook block instead of frame_id:

    boom_tip_frame_id    hook_block_frame_id  the hook block (core/hook.py), a   every tick (/tf)
                                              point mass: the world's axes
    hook_block_frame_id  load_frame_id        the load, as above                 every tick (/tf)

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
    hook_block: str = 'hook_block'

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> Frames:
        """Return the frame ids of flat parameter values (defaults fill gaps).

        The hook block's frame id is checked only with a hook block (hook.mass > 0).

        Raises:
            ParameterError: A frame id is empty or starts with '/', or two are the same.
        """
        v = {**config.defaults(), **values}
        names: tuple[str, ...] = ('frame_id', 'boom_tip_frame_id', 'load_frame_id', 'hook_frame_id')
        if hooked(v):
            names = (*names, 'hook_block_frame_id')
        for name in names:
            if not v[name] or v[name].startswith('/'):
                msg = f'parameter {name!r} must be a TF frame id (not empty, no leading /), got {v[name]!r}'
                raise ParameterError(msg)
        ids = [v[name] for name in names]
        if len(set(ids)) < len(ids):
            msg = f'the TF frames {", ".join(f"{n} = {i!r}" for n, i in zip(names, ids))} must differ'
            raise ParameterError(msg)
        world, boom_tip, load, hook = ids[:4]
        return cls(world, boom_tip, load, hook, v['hook_block_frame_id'])

    def dynamic(self, *, boom_tip: bool = True, hook: bool = False) -> tuple[tuple[str, str], ...]:
        """Return the (parent, child) pairs of /tf, in the order of dynamic_transforms().

        boom_tip False: without frame_id -> boom tip (a robot_state_publisher gives the crane's
        frames). hook True: a hook block, boom tip -> hook block -> load in place of frame_id -> load.
        """
        tip = ((self.world, self.boom_tip),) if boom_tip else ()
        if hook:
            return (*tip, (self.boom_tip, self.hook_block), (self.hook_block, self.load))
        return (*tip, (self.world, self.load))

    def static(self) -> tuple[tuple[str, str], ...]:
        """Return the (parent, child) pairs of /tf_static, in the order of static_transforms()."""
        return ((self.load, self.hook),)


def yaw(angle: float) -> tuple[float, float, float, float]:
    """Return the quaternion (qx, qy, qz, qw) of a rotation by angle (rad) about z."""
    return (0.0, 0.0, math.sin(0.5 * angle), math.cos(0.5 * angle))


def hooked(values: Mapping[str, Any]) -> bool:
    """Tell whether flat parameter values have a hook block (hook.mass > 0): the frames of Frames.dynamic(hook=True)."""
    return float(values.get('hook.mass', 0.0)) > 0.0


def dynamic_transforms(snap: Snapshot, hook_position: Sequence[float] | None = None) -> tuple[Transform, ...]:
    """Return the transforms of /tf at a snapshot: world -> boom tip, world -> load.

    hook_position: the hook block's position (the record's hook_position), with a hook block: then
    world -> boom tip, boom tip -> hook block, hook block -> load (Frames.dynamic(hook=True)).
    """
    w, x, y, z = snap.orientation
    slew = snap.joint_positions[0]
    tip = (*snap.boom_tip, *yaw(slew))
    if hook_position is None:
        load = (*snap.position, x, y, z, w)
        return tip, load  # type: ignore[return-value]
    hx, hy, hz = (float(v) for v in hook_position)
    dx, dy, dz = hx - snap.boom_tip[0], hy - snap.boom_tip[1], hz - snap.boom_tip[2]
    c, s = math.cos(slew), math.sin(slew)
    _, _, qz, qw = yaw(slew)
    hook = (c * dx + s * dy, -s * dx + c * dy, dz, 0.0, 0.0, -qz, qw)  # R_z(-slew): world axes to the tip's
    load = (snap.position[0] - hx, snap.position[1] - hy, snap.position[2] - hz, x, y, z, w)
    return tip, hook, load  # type: ignore[return-value]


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
