"""Rotations: unit quaternions (w, x, y, z) mapping body to world, and Bryant angles.

Bryant angles (Psi, theta, Phi) are intrinsic x-y'-z'' rotations: R = Rx(Psi) Ry(theta) Rz(Phi).
"""

from __future__ import annotations

import math

from .jit import jit

Quat = tuple[float, float, float, float]
Mat3 = tuple[
    tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]
]


def quat_multiply(p: Quat, q: Quat) -> Quat:
    """Return the Hamilton product p q."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    )


def quat_normalize(q: Quat) -> Quat:
    """Return q scaled to unit norm, with w >= 0 (the same rotation)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if q[0] < 0.0:
        n = -n
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@jit
def quat_to_matrix(q: Quat) -> Mat3:
    """Return the rotation matrix of the unit quaternion q (body to world)."""
    w, x, y, z = q
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return (
        (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)),
        (2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)),
        (2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)),
    )


@jit
def to_body(r: Mat3, v0: float, v1: float, v2: float) -> tuple[float, float, float]:
    """Return the world vector (v0, v1, v2) in the body frame of rotation matrix r: R^T v."""
    return (
        r[0][0] * v0 + r[1][0] * v1 + r[2][0] * v2,
        r[0][1] * v0 + r[1][1] * v1 + r[2][1] * v2,
        r[0][2] * v0 + r[1][2] * v1 + r[2][2] * v2,
    )


def axis_angle_quat(axis: int, angle: float) -> Quat:
    """Return the quaternion of a rotation by angle (rad) about body axis 0, 1 or 2."""
    h = 0.5 * angle
    s = math.sin(h)
    return (math.cos(h), s if axis == 0 else 0.0, s if axis == 1 else 0.0, s if axis == 2 else 0.0)


def bryant_to_quat(psi: float, theta: float, phi: float) -> Quat:
    """Return the quaternion of Bryant angles: R = Rx(psi) Ry(theta) Rz(phi)."""
    q = quat_multiply(axis_angle_quat(0, psi), axis_angle_quat(1, theta))
    return quat_normalize(quat_multiply(q, axis_angle_quat(2, phi)))


def matrix_to_bryant(r: Mat3) -> tuple[float, float, float]:
    """Return the Bryant angles (psi, theta, phi) of a rotation matrix, theta in [-pi/2, pi/2].

    At theta = +-pi/2 (gimbal lock) only psi + phi or psi - phi is defined; phi is then 0.
    """
    s = max(-1.0, min(1.0, r[0][2]))
    theta = math.asin(s)
    if abs(s) < 1.0 - 1e-12:
        psi = math.atan2(-r[1][2], r[2][2])
        phi = math.atan2(-r[0][1], r[0][0])
    else:
        psi = math.atan2(r[2][1], r[1][1])
        phi = 0.0
    return (psi, theta, phi)


def quat_to_bryant(q: Quat) -> tuple[float, float, float]:
    """Return the Bryant angles (psi, theta, phi) of a unit quaternion."""
    return matrix_to_bryant(quat_to_matrix(q))
