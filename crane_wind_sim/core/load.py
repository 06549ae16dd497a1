"""Equations of motion of the rigid-body load on its rope (paper eq. 1-13, generalised).

State vector y (13): centre of mass p (world, m), its velocity v (world, m/s), orientation q
(unit quaternion w, x, y, z, body to world) and angular velocity omega (body frame, rad/s).

derivatives() is the one implementation of the right-hand side; it works on flat float arrays so
that numba can compile it (see jit.py). LoadModel packs the parameters for it. With the wind on
the rope (rope.diameter, rope.drag_coefficient), the share of its drag that the rope's lower end
carries (rope_drag.py) acts at the hook point, a force and a torque. With a hook block (hook.mass > 0)
the kernel takes hook.py's model instead.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .aero import drag_force, profile_factor
from .jit import jit
from .params import SimParams
from .rope_drag import rope_drag
from .rotation import Mat3, quat_to_matrix

Vec3 = tuple[float, float, float]

STATE_SIZE = 13
CENTRE_OF_MASS = slice(0, 3)
"""The centre of mass p in the state vector (world, m)."""

# Layout of the constants array.
C_MASS, C_JX, C_JY, C_JZ, C_HX, C_HY, C_HZ, C_A, C_B, C_C = range(10)
C_CD, C_RHO, C_RELATIVE, C_PROFILE, C_ZA, C_EXPONENT, C_G, C_RIGID, C_EA, C_DAMPING = range(10, 20)
# The additions, off at 0 (hook.py, rope_drag.py): hook block mass and drag area C_D A, sling length,
# the rope's drag coefficient times its diameter.
C_HOOK_MASS, C_HOOK_AREA, C_SLING, C_ROPE_DRAG = range(20, 24)
N_CONSTS = 24

# Layout of the rope-ends array: tip (3), tip velocity (3), tip acceleration (3), chi, chi', chi''.
ENDS_SIZE = 12


class RopeEnds(NamedTuple):
    """The rope's upper end and paid-out length, with their derivatives, at one instant."""

    tip: Vec3
    tip_velocity: Vec3
    tip_acceleration: Vec3
    length: float
    length_rate: float
    length_acceleration: float

    def as_array(self) -> np.ndarray:
        """Return the flat array derivatives() takes."""
        return np.array(
            (*self.tip, *self.tip_velocity, *self.tip_acceleration,
             self.length, self.length_rate, self.length_acceleration)
        )


class Forces(NamedTuple):
    """What acts on the load at one instant."""

    tension: float
    """Rope tension T, N (negative: a rigid rope would have to push, i.e. it went slack)."""
    rope_direction: Vec3
    """Unit vector from the boom tip to the hook, world frame."""
    wind_velocity: Vec3
    """Air velocity at the load's height, world frame, m/s."""
    wind_force: Vec3
    """Wind force at the centre of mass, world frame, N."""
    effective_area: float
    """Area projected across the relative wind, m^2."""
    hook_distance: float
    """|d|, the distance from the boom tip to the hook, m."""


@jit
def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit
def _mul(r: Mat3, v: Vec3) -> Vec3:
    return (
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    )


@jit
def _mul_t(r: Mat3, v: Vec3) -> Vec3:
    return (
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    )


@jit
def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def body_rates(dy: np.ndarray, y: np.ndarray, force: Vec3, tension: float, u: Vec3, a0: Vec3, a1: Vec3,
               m: float, g: float) -> None:
    """Write the load's rates into dy[0:13]: p' = v, v' = (F - T u)/m - g e_z, q' = q (0, omega)/2, omega' = a0 + T a1.

    force is every force but the rope's and gravity, T u the rope's (or the sling's) pull on the
    hook point, a0 + T a1 the body-frame angular acceleration (Euler's equations).
    """
    qw, qx, qy, qz, wx, wy, wz = y[6], y[7], y[8], y[9], y[10], y[11], y[12]
    dy[0] = y[3]
    dy[1] = y[4]
    dy[2] = y[5]
    dy[3] = (force[0] - tension * u[0]) / m
    dy[4] = (force[1] - tension * u[1]) / m
    dy[5] = (force[2] - tension * u[2]) / m - g
    dy[6] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    dy[7] = 0.5 * (qw * wx + qy * wz - qz * wy)
    dy[8] = 0.5 * (qw * wy - qx * wz + qz * wx)
    dy[9] = 0.5 * (qw * wz + qx * wy - qy * wx)
    dy[10] = a0[0] + tension * a1[0]
    dy[11] = a0[1] + tension * a1[1]
    dy[12] = a0[2] + tension * a1[2]


@jit
def derivatives(
    y: np.ndarray, c: np.ndarray, ends: np.ndarray, wind: np.ndarray
) -> tuple[np.ndarray, float, Vec3, Vec3, Vec3, float, float]:
    """Return dy/dt and the forces at state y.

    Args:
        y: State vector (13).
        c: Constants (layout C_*).
        ends: The rope's upper end and length at this instant (layout of RopeEnds).
        wind: Air velocity at the anemometer, world frame, m/s (3).

    Returns:
        (dy/dt, tension, rope direction, air velocity at the load, wind force, effective area,
        distance from the tip to the hook).
    """
    px, py, pz, vx, vy, vz = y[0], y[1], y[2], y[3], y[4], y[5]
    qw, qx, qy, qz, wx, wy, wz = y[6], y[7], y[8], y[9], y[10], y[11], y[12]
    n = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    r = quat_to_matrix((qw * n, qx * n, qy * n, qz * n))
    m = c[C_MASS]
    jx, jy, jz = c[C_JX], c[C_JY], c[C_JZ]
    h = (c[C_HX], c[C_HY], c[C_HZ])
    omega = (wx, wy, wz)
    tip = (ends[0], ends[1], ends[2])
    tip_v = (ends[3], ends[4], ends[5])
    chi, chid, chidd = ends[9], ends[10], ends[11]

    k = 1.0
    if c[C_PROFILE] != 0.0:
        k = profile_factor(pz, c[C_ZA], c[C_EXPONENT])
    air = (k * wind[0], k * wind[1], k * wind[2])
    if c[C_RELATIVE] != 0.0:
        v_rel = (air[0] - vx, air[1] - vy, air[2] - vz)
    else:
        v_rel = air
    force, area = drag_force(r, (c[C_A], c[C_B], c[C_C]), c[C_CD], c[C_RHO], v_rel)

    rh = _mul(r, h)
    d = (px + rh[0] - tip[0], py + rh[1] - tip[1], pz + rh[2] - tip[2])
    dist = math.sqrt(_dot(d, d))
    u = (d[0] / dist, d[1] / dist, d[2] / dist)
    w_h = _cross(omega, h)
    rwh = _mul(r, w_h)
    dd = (vx + rwh[0] - tip_v[0], vy + rwh[1] - tip_v[1], vz + rwh[2] - tip_v[2])
    # Euler's equations without the rope: J w' = -w x J w (tau_w = 0 in the base model).
    gyro = _cross(omega, (jx * wx, jy * wy, jz * wz))
    a0 = (-gyro[0] / jx, -gyro[1] / jy, -gyro[2] / jz)
    # The rope's torque about the centre of mass is h x (-T u_B): w' = a0 + T a1.
    s = _cross(h, _mul_t(r, u))
    a1 = (-s[0] / jx, -s[1] / jy, -s[2] / jz)
    g = c[C_G]
    ext = force
    if c[C_ROPE_DRAG] != 0.0:  # the wind on the rope, its lower end's share at the hook point (rope_drag.py)
        low, _ = rope_drag(tip, tip_v, (tip[0] + d[0], tip[1] + d[1], tip[2] + d[2]),
                           (tip_v[0] + dd[0], tip_v[1] + dd[1], tip_v[2] + dd[2]), wind,
                           0.5 * c[C_RHO] * c[C_ROPE_DRAG], c[C_RELATIVE] != 0.0, c[C_PROFILE] != 0.0,
                           c[C_ZA], c[C_EXPONENT])
        ext = (force[0] + low[0], force[1] + low[1], force[2] + low[2])
        tau = _cross(h, _mul_t(r, low))
        a0 = (a0[0] + tau[0] / jx, a0[1] + tau[1] / jy, a0[2] + tau[2] / jz)

    if c[C_RIGID] != 0.0:
        # d'' = D0 + T D1; the constraint d.d'' + |d'|^2 = chi chi'' + chi'^2 fixes T.
        c0 = _mul(r, _cross(a0, h))
        cc = _mul(r, _cross(omega, w_h))
        d0 = (
            ext[0] / m + c0[0] + cc[0] - ends[6],
            ext[1] / m + c0[1] + cc[1] - ends[7],
            -g + ext[2] / m + c0[2] + cc[2] - ends[8],
        )
        c1 = _mul(r, _cross(a1, h))
        d1 = (-u[0] / m + c1[0], -u[1] / m + c1[1], -u[2] / m + c1[2])
        rhs = _dot(d, d0) + _dot(dd, dd) - chid * chid - chi * chidd
        tension = -rhs / _dot(d, d1)
    else:
        stretch = dist - chi
        tension = 0.0
        if stretch > 0.0:
            rate = _dot(d, dd) / dist - chid
            tension = max(0.0, c[C_EA] * stretch / chi + c[C_DAMPING] * rate)

    dy = np.empty(13)
    body_rates(dy, y, ext, tension, u, a0, a1, m, g)
    return dy, tension, u, air, force, area, dist


@jit
def project(y: np.ndarray, c: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Return y with a unit quaternion and, for the rigid rope, |d| = chi and d.d' = chi chi'.

    The centre of mass is moved along the rope, and its velocity changed along the rope,
    by the least amount that satisfies the constraint and its derivative.
    """
    y = y.copy()
    n = math.sqrt(y[6] ** 2 + y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
    if y[6] < 0.0:
        n = -n
    for i in range(6, 10):
        y[i] /= n
    if c[C_RIGID] == 0.0:
        return y
    r = quat_to_matrix((y[6], y[7], y[8], y[9]))
    h = (c[C_HX], c[C_HY], c[C_HZ])
    rh = _mul(r, h)
    d = (y[0] + rh[0] - ends[0], y[1] + rh[1] - ends[1], y[2] + rh[2] - ends[2])
    dist = math.sqrt(_dot(d, d))
    chi, chid = ends[9], ends[10]
    for i in range(3):
        u = d[i] / dist
        y[i] += (chi - dist) * u
    # Now d = chi u.
    rwh = _mul(r, _cross((y[10], y[11], y[12]), h))
    dd = (y[3] + rwh[0] - ends[3], y[4] + rwh[1] - ends[4], y[5] + rwh[2] - ends[5])
    u3 = (d[0] / dist, d[1] / dist, d[2] / dist)
    dv = chid - _dot(u3, dd)
    for i in range(3):
        y[3 + i] += dv * u3[i]
    return y


class LoadModel:
    """The load's equations of motion for one set of parameters."""

    def __init__(self, params: SimParams) -> None:
        """Pack the constants of params."""
        load = params.load
        aero = params.aero
        c = np.zeros(N_CONSTS)
        c[C_MASS] = load.mass
        c[C_JX:C_JZ + 1] = load.principal_inertia
        c[C_HX:C_HZ + 1] = load.hook_offset  # type: ignore[assignment]
        c[C_A:C_C + 1] = load.size
        c[C_CD] = load.drag_coefficient
        c[C_RHO] = aero.air_density
        c[C_RELATIVE] = float(aero.relative_velocity)
        c[C_PROFILE] = float(aero.profile == 'power_law')
        c[C_ZA] = aero.anemometer_height
        c[C_EXPONENT] = aero.profile_exponent
        c[C_G] = params.gravity
        c[C_RIGID] = float(params.rope.model == 'rigid')
        c[C_EA] = params.rope.stiffness
        c[C_DAMPING] = params.rope.damping
        c[C_HOOK_MASS] = params.hook.mass
        c[C_HOOK_AREA] = params.hook.drag_area
        c[C_SLING] = params.hook.sling_length
        c[C_ROPE_DRAG] = params.rope.drag_coefficient * params.rope.diameter
        self.consts = c
        self.mass = load.mass
        self.inertia: Vec3 = load.principal_inertia
        self.hook: Vec3 = load.hook_offset  # type: ignore[assignment]
        self.gravity = params.gravity
        self.rigid = params.rope.model == 'rigid'

    def evaluate(
        self, y: np.ndarray | list[float], ends: RopeEnds, wind: Vec3
    ) -> tuple[list[float], Forces]:
        """Return dy/dt and the forces at state y.

        Args:
            y: State vector (13).
            ends: The rope's upper end and length at this instant.
            wind: Air velocity at the anemometer, world frame, m/s.

        Returns:
            (dy/dt as a list of 13 floats, the forces acting).
        """
        dy, *forces = derivatives(
            np.asarray(y, dtype=float), self.consts, ends.as_array(), np.asarray(wind, dtype=float)
        )
        return dy.tolist(), Forces(*forces)  # type: ignore[arg-type]  # the kernel's tuple of arrays and floats

    def project(self, y: np.ndarray, ends: RopeEnds) -> np.ndarray:
        """Return y projected onto the rope constraint (see project())."""
        return project(np.asarray(y, dtype=float), self.consts, ends.as_array())

    def hook_kinematics(self, y: np.ndarray, ends: RopeEnds) -> tuple[Vec3, Vec3, Mat3]:
        """Return d = hook - tip, its rate, and the rotation matrix at state y."""
        vals = y.tolist()
        r = quat_to_matrix((vals[6], vals[7], vals[8], vals[9]))
        rh = _mul(r, self.hook)
        d = (vals[0] + rh[0] - ends.tip[0], vals[1] + rh[1] - ends.tip[1], vals[2] + rh[2] - ends.tip[2])
        rwh = _mul(r, _cross((vals[10], vals[11], vals[12]), self.hook))
        dd = (
            vals[3] + rwh[0] - ends.tip_velocity[0],
            vals[4] + rwh[1] - ends.tip_velocity[1],
            vals[5] + rwh[2] - ends.tip_velocity[2],
        )
        return d, dd, r

    def energy(self, y: np.ndarray) -> float:
        """Return kinetic plus potential energy, J (potential zero at z = 0)."""
        v = y[3:6]
        w = y[10:13]
        jx, jy, jz = self.inertia
        rot = 0.5 * (jx * w[0] ** 2 + jy * w[1] ** 2 + jz * w[2] ** 2)
        return float(0.5 * self.mass * (v @ v) + rot + self.mass * self.gravity * y[2])

    def angular_momentum(self, y: np.ndarray, point: Vec3) -> np.ndarray:
        """Return the load's angular momentum about a point, world frame, kg m^2/s."""
        vals = y.tolist()
        r = np.array(quat_to_matrix((vals[6], vals[7], vals[8], vals[9])))
        arm = y[0:3] - np.asarray(point)
        spin = r @ (np.asarray(self.inertia) * y[10:13])
        return self.mass * np.cross(arm, y[3:6]) + spin
