"""The hook block and the sling: the load on a double pendulum (used when hook.mass > 0).

The rope runs from the boom tip Gamma to the hook block, a point mass m_h at P_h; the winch pays out
the rope above the hook (|P_h - Gamma| = chi). The load, the rigid box of load.py, hangs from the
hook by the sling from P_h to its hook point H = p + R h_B, of fixed length l_s, rigid while taut.
With d1 = P_h - Gamma, u1 = d1/|d1|, d2 = H - P_h, u2 = d2/|d2|, the rope tension T1 and the sling
tension T2:

    m_h P_h'' = m_h g + F_h + F_E - T1 u1 + T2 u2
    m p''     = m g + F_w - T2 u2
    J w' + w x J w = R^T ((R h_B) x (-T2 u2))
    |d1| = chi:  d1 . d1'' + |d1'|^2 = chi chi'' + chi'^2          (rigid rope)
    |d2| = l_s:  d2 . d2'' + |d2'|^2 = 0                           (the sling)

F_w is the load's drag (aero.py, eq. 14-15), F_h = 1/2 rho (C_D A)_h |v_r| v_r the hook block's own
drag in the air at its height (C_D A: hook.size), and F_E the rope's drag lumped at its lower end
(rope_drag.py). d1'' and d2'' are linear in (T1, T2): the two constraints give a 2 x 2 linear system,
solved by Cramer's rule at every evaluation. With the elastic rope, T1 = max(0, EA (|d1| - chi)/chi
+ c |d1|') while taut and only T2 is solved for (the sling stays rigid). T < 0 means that a rigid
rope (or the sling) would push: it went slack, which fill() reports (slack, sling_tension < 0).
project() puts the hook on the rope's sphere and the load on the sling's, positions and
velocities, after each tick: the rope first (moving the hook), then the sling (moving the load).

State vector (HOOKED_STATE_SIZE = 19): load.py's 13, then P_h (3) and P_h' (3), world frame. The
model is the two-mass double pendulum for a load of negligible size, and the rigid-body load's
double pendulum otherwise. With hook.mass = 0 none of this runs: the kernel takes load.py's model.
"""

from __future__ import annotations

import math

import numpy as np

from .aero import drag_force, profile_factor
from .jit import jit
from .load import (
    C_A,
    C_B,
    C_C,
    C_CD,
    C_DAMPING,
    C_EA,
    C_EXPONENT,
    C_G,
    C_HOOK_AREA,
    C_HOOK_MASS,
    C_HX,
    C_HY,
    C_HZ,
    C_JX,
    C_JY,
    C_JZ,
    C_MASS,
    C_PROFILE,
    C_RELATIVE,
    C_RHO,
    C_RIGID,
    C_ROPE_DRAG,
    C_SLING,
    C_ZA,
    STATE_SIZE,
    _cross,
    _dot,
    _mul,
    _mul_t,
    body_rates,
)
from .rope_drag import rope_drag
from .rotation import quat_to_matrix

Vec3 = tuple[float, float, float]

HOOKED_STATE_SIZE = STATE_SIZE + 6
"""The state with a hook block: the load's 13, the hook's position and velocity."""
HOOK_POSITION = slice(STATE_SIZE, STATE_SIZE + 3)
HOOK_VELOCITY = slice(STATE_SIZE + 3, STATE_SIZE + 6)


@jit
def hook_derivatives(
    y: np.ndarray, c: np.ndarray, ends: np.ndarray, wind: np.ndarray
) -> tuple[np.ndarray, float, Vec3, Vec3, Vec3, float, float, float]:
    """Return dy/dt and the forces at state y (19) with a hook block.

    Args:
        y: State vector (HOOKED_STATE_SIZE).
        c: Constants (load.py's layout C_*).
        ends: The rope's upper end and length at this instant (load.RopeEnds' layout).
        wind: Air velocity at the anemometer, world frame, m/s (3).

    Returns:
        (dy/dt, rope tension T1, rope direction u1, air velocity at the load, wind force on the
        load, its effective area, distance from the tip to the hook, sling tension T2).
    """
    px, py, pz, vx, vy, vz = y[0], y[1], y[2], y[3], y[4], y[5]
    qw, qx, qy, qz, wx, wy, wz = y[6], y[7], y[8], y[9], y[10], y[11], y[12]
    hp = (y[13], y[14], y[15])
    hv = (y[16], y[17], y[18])
    n = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    r = quat_to_matrix((qw * n, qx * n, qy * n, qz * n))
    m = c[C_MASS]
    mh = c[C_HOOK_MASS]
    jx, jy, jz = c[C_JX], c[C_JY], c[C_JZ]
    h = (c[C_HX], c[C_HY], c[C_HZ])
    omega = (wx, wy, wz)
    tip = (ends[0], ends[1], ends[2])
    tip_v = (ends[3], ends[4], ends[5])
    tip_a = (ends[6], ends[7], ends[8])
    chi, chid, chidd = ends[9], ends[10], ends[11]
    g = c[C_G]
    relative = c[C_RELATIVE] != 0.0
    profile = c[C_PROFILE] != 0.0

    k = profile_factor(pz, c[C_ZA], c[C_EXPONENT]) if profile else 1.0
    air = (k * wind[0], k * wind[1], k * wind[2])
    v_rel = (air[0] - vx, air[1] - vy, air[2] - vz) if relative else air
    force, area = drag_force(r, (c[C_A], c[C_B], c[C_C]), c[C_CD], c[C_RHO], v_rel)

    # The hook block's forces but the rope's and the sling's tensions.
    kh = profile_factor(hp[2], c[C_ZA], c[C_EXPONENT]) if profile else 1.0
    hr = (kh * wind[0], kh * wind[1], kh * wind[2])
    if relative:
        hr = (hr[0] - hv[0], hr[1] - hv[1], hr[2] - hv[2])
    hs = math.sqrt(_dot(hr, hr))
    kd = 0.5 * c[C_RHO] * c[C_HOOK_AREA] * hs
    fh = (kd * hr[0], kd * hr[1], kd * hr[2] - mh * g)
    if c[C_ROPE_DRAG] != 0.0:
        low, _ = rope_drag(tip, tip_v, hp, hv, wind, 0.5 * c[C_RHO] * c[C_ROPE_DRAG], relative, profile,
                           c[C_ZA], c[C_EXPONENT])
        fh = (fh[0] + low[0], fh[1] + low[1], fh[2] + low[2])
    ah = (fh[0] / mh, fh[1] / mh, fh[2] / mh)

    d1 = (hp[0] - tip[0], hp[1] - tip[1], hp[2] - tip[2])
    dist1 = math.sqrt(_dot(d1, d1))
    u1 = (d1[0] / dist1, d1[1] / dist1, d1[2] / dist1)
    dd1 = (hv[0] - tip_v[0], hv[1] - tip_v[1], hv[2] - tip_v[2])

    rh = _mul(r, h)
    d2 = (px + rh[0] - hp[0], py + rh[1] - hp[1], pz + rh[2] - hp[2])
    dist2 = math.sqrt(_dot(d2, d2))
    u2 = (d2[0] / dist2, d2[1] / dist2, d2[2] / dist2)
    w_h = _cross(omega, h)
    rwh = _mul(r, w_h)
    dd2 = (vx + rwh[0] - hv[0], vy + rwh[1] - hv[1], vz + rwh[2] - hv[2])

    gyro = _cross(omega, (jx * wx, jy * wy, jz * wz))
    a0 = (-gyro[0] / jx, -gyro[1] / jy, -gyro[2] / jz)
    s = _cross(h, _mul_t(r, u2))
    a1 = (-s[0] / jx, -s[1] / jy, -s[2] / jz)
    # d2'' = b0 + T1 u1/m_h + T2 b2
    c0 = _mul(r, _cross(a0, h))
    cc = _mul(r, _cross(omega, w_h))
    b0 = (force[0] / m + c0[0] + cc[0] - ah[0], force[1] / m + c0[1] + cc[1] - ah[1],
          -g + force[2] / m + c0[2] + cc[2] - ah[2])
    c1 = _mul(r, _cross(a1, h))
    b2 = (-u2[0] / m + c1[0] - u2[0] / mh, -u2[1] / m + c1[1] - u2[1] / mh, -u2[2] / m + c1[2] - u2[2] / mh)
    m21 = _dot(d2, u1) / mh
    m22 = _dot(d2, b2)
    r2 = _dot(d2, b0) + _dot(dd2, dd2)
    if c[C_RIGID] != 0.0:
        # d1'' = (ah - tip_a) - T1 u1/m_h + T2 u2/m_h
        m11 = -_dot(d1, u1) / mh
        m12 = _dot(d1, u2) / mh
        r1 = (_dot(d1, (ah[0] - tip_a[0], ah[1] - tip_a[1], ah[2] - tip_a[2])) + _dot(dd1, dd1)
              - chid * chid - chi * chidd)
        det = m11 * m22 - m12 * m21
        tension = (m12 * r2 - m22 * r1) / det
        sling = (m21 * r1 - m11 * r2) / det
    else:
        stretch = dist1 - chi
        tension = 0.0
        if stretch > 0.0:
            rate = _dot(d1, dd1) / dist1 - chid
            tension = max(0.0, c[C_EA] * stretch / chi + c[C_DAMPING] * rate)
        sling = -(r2 + tension * m21) / m22

    dy = np.empty(HOOKED_STATE_SIZE)
    body_rates(dy, y, force, sling, u2, a0, a1, m, g)  # the load, hanging from the sling
    for i in range(3):
        dy[13 + i] = hv[i]
        dy[16 + i] = ah[i] + (sling * u2[i] - tension * u1[i]) / mh
    return dy, tension, u1, air, force, area, dist1, sling


@jit
def hook_project(y: np.ndarray, c: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Return y (19) with a unit quaternion, the hook on the rigid rope's sphere and the load on the sling's.

    The hook is moved along the rope (|d1| = chi, d1 . d1' = chi chi'), then the load's centre of
    mass along the sling (|d2| = l_s, d2 . d2' = 0), each by the least amount.
    """
    y = y.copy()
    n = math.sqrt(y[6] ** 2 + y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
    if y[6] < 0.0:
        n = -n
    for i in range(6, 10):
        y[i] /= n
    if c[C_RIGID] != 0.0:
        d = (y[13] - ends[0], y[14] - ends[1], y[15] - ends[2])
        dist = math.sqrt(_dot(d, d))
        u = (d[0] / dist, d[1] / dist, d[2] / dist)
        for i in range(3):
            y[13 + i] += (ends[9] - dist) * u[i]
        dv = ends[10] - (u[0] * (y[16] - ends[3]) + u[1] * (y[17] - ends[4]) + u[2] * (y[18] - ends[5]))
        for i in range(3):
            y[16 + i] += dv * u[i]
    r = quat_to_matrix((y[6], y[7], y[8], y[9]))
    h = (c[C_HX], c[C_HY], c[C_HZ])
    rh = _mul(r, h)
    d = (y[0] + rh[0] - y[13], y[1] + rh[1] - y[14], y[2] + rh[2] - y[15])
    dist = math.sqrt(_dot(d, d))
    u = (d[0] / dist, d[1] / dist, d[2] / dist)
    for i in range(3):
        y[i] += (c[C_SLING] - dist) * u[i]
    rwh = _mul(r, _cross((y[10], y[11], y[12]), h))
    dd = (y[3] + rwh[0] - y[16], y[4] + rwh[1] - y[17], y[5] + rwh[2] - y[18])
    dv = -_dot(u, dd)
    for i in range(3):
        y[3 + i] += dv * u[i]
    return y


@jit
def sling_force(y: np.ndarray, c: np.ndarray, sling: float) -> Vec3:
    """Return the sling's force on the load, -T2 u2, N, at state y (19) with sling tension T2.

    u2 is hook_derivatives' direction from the hook to the load's hook point (the quaternion normalised
    as there).
    """
    qw, qx, qy, qz = y[6], y[7], y[8], y[9]
    n = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    r = quat_to_matrix((qw * n, qx * n, qy * n, qz * n))
    rh = _mul(r, (c[C_HX], c[C_HY], c[C_HZ]))
    d2 = (y[0] + rh[0] - y[13], y[1] + rh[1] - y[14], y[2] + rh[2] - y[15])
    k = -sling / math.sqrt(_dot(d2, d2))
    return (k * d2[0], k * d2[1], k * d2[2])


def hooked_state(y: np.ndarray, hook: Vec3, direction: Vec3, sling_length: float, hook_offset: Vec3) -> np.ndarray:
    """Return the state (19) of the load state y (13) hung below a hook at rest at hook, the sling along direction.

    The load's orientation and angular velocity are y's; its centre of mass is placed so that its hook
    point lies sling_length from the hook along the unit vector direction, with no velocity along the sling.
    """
    vals = y.tolist()
    r = quat_to_matrix((vals[6], vals[7], vals[8], vals[9]))
    rh = _mul(r, hook_offset)
    out = np.zeros(HOOKED_STATE_SIZE)
    out[:STATE_SIZE] = y
    out[0:3] = [hook[i] + sling_length * direction[i] - rh[i] for i in range(3)]
    rwh = _mul(r, _cross((vals[10], vals[11], vals[12]), hook_offset))
    out[3:6] = [-rwh[i] for i in range(3)]
    out[HOOK_POSITION] = hook
    return out


def hook_energy(y: np.ndarray, hook_mass: float, gravity: float) -> float:
    """Return the hook block's kinetic plus potential energy, J (potential zero at z = 0)."""
    v = y[HOOK_VELOCITY]
    return float(0.5 * hook_mass * (v @ v) + hook_mass * gravity * y[STATE_SIZE + 2])
