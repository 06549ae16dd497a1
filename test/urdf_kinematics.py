"""Forward kinematics of a URDF as urdf_parser_py reads it (each joint's origin, axis, type, mimic),
composed here and not by the generator's code: for test_urdf.py and ros/test_robot_description.py."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Return the rotation matrix of angle (rad) about a unit axis (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k @ k


def rpy_matrix(rpy: list[float]) -> np.ndarray:
    """Return URDF's fixed-axis roll-pitch-yaw rotation: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    return rotation(np.array([0.0, 0.0, 1.0]), y) @ rotation(np.array([0.0, 1.0, 0.0]), p) @ rotation(
        np.array([1.0, 0.0, 0.0]), r)


def forward(robot: Any, link: str, q: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Return (position, rotation) of a link in the root link's frame at joint positions q."""
    by_child = {j.child: j for j in robot.joints}
    chain = []
    while link in by_child:
        chain.append(by_child[link])
        link = by_child[link].parent
    pos, rot = np.zeros(3), np.eye(3)
    for joint in reversed(chain):
        origin = joint.origin
        pos = pos + rot @ np.array(origin.xyz)
        rot = rot @ rpy_matrix(origin.rpy)
        if joint.type == 'fixed':
            continue
        value = q[joint.mimic.joint] * joint.mimic.multiplier + (joint.mimic.offset or 0.0) if joint.mimic \
            else q[joint.name]
        axis = np.array(joint.axis)
        if joint.type in ('revolute', 'continuous'):
            rot = rot @ rotation(axis, value)
        else:
            assert joint.type == 'prismatic', joint.type
            pos = pos + rot @ (axis * value)
    return pos, rot
