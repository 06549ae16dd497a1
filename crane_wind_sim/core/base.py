"""A moving crane base (a truck on a slope, a crane on a vessel): its motion and the boom tip it carries.

The crane's kinematics (crane.py) give the boom tip Gamma_c, its velocity and acceleration in the
base frame: the frame of physics.md's world `W` when the base stands still (origin on the slew axis
at ground level, z up). The base moves kinematically; the load's dynamics stay inertial (world
frame), so the base enters them only through the rope's upper end:

    Gamma   = P + R Gamma_c
    Gamma'  = P' + R' Gamma_c + R Gamma_c'
    Gamma'' = P'' + R'' Gamma_c + 2 R' Gamma_c' + R Gamma_c''

P is the base origin in the world and R = Ry(theta_b) Rx(phi_b) its orientation (REP 103 roll
phi_b about x, then pitch theta_b about y, both about the base origin; no yaw). Their parts:

- the driven translation: the base acceleration input a_b (world frame, held as the joints'
  commands are, constant over a tick), integrated exactly, p_b' = v_b, v_b' = a_b;
- a harmonic sea state: heave z_h = A_z sin(w_z t + phi_z) (upward), roll and pitch
  A sin(w t + phi) about the base origin, t the sim time, s;
- a static tilt (roll, pitch) of the ground: a truck on a slope.

    P = p_b + (0, 0, z_h),   phi_b = phi_0 + roll(t),   theta_b = theta_0 + pitch(t)

Assumptions: the base is rigid and its motion prescribed (no reaction of the crane or the load on
it: a vessel much heavier than the load, a truck on firm ground); roll and pitch turn about the
base origin (not a vessel's centre of flotation: place the origin there by the crane's geometry);
gravity stays along world -z. With the base still (no input, no sea state, no tilt), none of this
is evaluated: the kernel's arithmetic for a fixed base is the one of crane.py alone.

A base block (layout B_*, BASE_SIZE floats) carries the motion at a piece's start: whether the base
moves, the driven part's position, velocity and acceleration, the sim time, the sea state and the
tilt. The kernel holds one in a piece's argument array and one in its setup (the sea state and
tilt of the parameters).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import jit

Vec3 = tuple[float, float, float]

B_ON = 0
"""Non-zero: the base moves (the block is read)."""
B_P = 1
"""The driven translation p_b at the piece's start, world frame, m (3)."""
B_V = 4
"""Its velocity v_b, m/s (3)."""
B_A = 7
"""The base acceleration input a_b, m/s^2 (3), constant over the tick."""
B_T = 10
"""Sim time at the piece's start, s."""
B_HEAVE = 11
B_ROLL = 14
B_PITCH = 17
"""Each harmonic: amplitude (m or rad), angular frequency (rad/s), phase (rad)."""
B_TILT = 20
"""The static roll and pitch of the ground, rad (2)."""
BASE_SIZE = 22


def sea_state(params: object) -> np.ndarray:
    """Return a base block of the parameters' sea state and tilt (params: a SimParams); B_ON set if any acts."""
    b = np.zeros(BASE_SIZE)
    base = params.base  # type: ignore[attr-defined]
    for at, (amp, period, phase) in ((B_HEAVE, base.heave), (B_ROLL, base.roll), (B_PITCH, base.pitch)):
        if amp != 0.0 and period > 0.0:
            b[at] = amp
            b[at + 1] = 2.0 * math.pi / period
            b[at + 2] = phase
    b[B_TILT] = base.tilt[0]
    b[B_TILT + 1] = base.tilt[1]
    b[B_ON] = float(bool(np.any(b[B_HEAVE:] != 0.0)))
    return b


@jit
def _harmonic(b: np.ndarray, at: int, s: float) -> Vec3:
    """Return A sin(w s + phase) and its first and second derivatives."""
    amp, w = b[at], b[at + 1]
    x = w * s + b[at + 2]
    sn, cs = math.sin(x), math.cos(x)
    return amp * sn, amp * w * cs, -amp * w * w * sn


@jit
def _rot_x(u: Vec3, ud: Vec3, udd: Vec3, ang: float, rate: float, acc: float) -> tuple[Vec3, Vec3, Vec3]:
    """Return Rx(ang) u and its derivatives, u and ang moving (the product rule twice)."""
    c, s = math.cos(ang), math.sin(ang)
    r = (u[0], c * u[1] - s * u[2], s * u[1] + c * u[2])  # Rx u
    d = (0.0, -s * u[1] - c * u[2], c * u[1] - s * u[2])  # Rx' u (d/d ang)
    dv = (0.0, -s * ud[1] - c * ud[2], c * ud[1] - s * ud[2])  # Rx' u'
    rv = (ud[0], c * ud[1] - s * ud[2], s * ud[1] + c * ud[2])  # Rx u'
    ra = (udd[0], c * udd[1] - s * udd[2], s * udd[1] + c * udd[2])  # Rx u''
    vel = (rate * d[0] + rv[0], rate * d[1] + rv[1], rate * d[2] + rv[2])
    # Rx'' u = -(Rx u - u_x e_x)
    dd = (0.0, -r[1], -r[2])
    acc3 = (acc * d[0] + rate * rate * dd[0] + 2.0 * rate * dv[0] + ra[0],
            acc * d[1] + rate * rate * dd[1] + 2.0 * rate * dv[1] + ra[1],
            acc * d[2] + rate * rate * dd[2] + 2.0 * rate * dv[2] + ra[2])
    return r, vel, acc3


@jit
def _rot_y(u: Vec3, ud: Vec3, udd: Vec3, ang: float, rate: float, acc: float) -> tuple[Vec3, Vec3, Vec3]:
    """Return Ry(ang) u and its derivatives, u and ang moving."""
    c, s = math.cos(ang), math.sin(ang)
    r = (c * u[0] + s * u[2], u[1], -s * u[0] + c * u[2])
    d = (-s * u[0] + c * u[2], 0.0, -c * u[0] - s * u[2])
    dv = (-s * ud[0] + c * ud[2], 0.0, -c * ud[0] - s * ud[2])
    rv = (c * ud[0] + s * ud[2], ud[1], -s * ud[0] + c * ud[2])
    ra = (c * udd[0] + s * udd[2], udd[1], -s * udd[0] + c * udd[2])
    vel = (rate * d[0] + rv[0], rate * d[1] + rv[1], rate * d[2] + rv[2])
    dd = (-r[0], 0.0, -r[2])
    acc3 = (acc * d[0] + rate * rate * dd[0] + 2.0 * rate * dv[0] + ra[0],
            acc * d[1] + rate * rate * dd[1] + 2.0 * rate * dv[1] + ra[1],
            acc * d[2] + rate * rate * dd[2] + 2.0 * rate * dv[2] + ra[2])
    return r, vel, acc3


@jit
def moved(
    b: np.ndarray, at: int, t: float, pos: Vec3, vel: Vec3, acc: Vec3,
) -> tuple[Vec3, Vec3, Vec3]:
    """Return a point's world position, velocity and acceleration from those in the base frame.

    Args:
        b: An array holding a base block at offset at (layout B_*).
        at: The block's offset.
        t: Time since the block's B_T, s (into the piece).
        pos, vel, acc: The point in the base frame and its derivatives (the boom tip of crane.py).
    """
    s = b[at + B_T] + t
    z, zd, zdd = _harmonic(b, at + B_HEAVE, s)
    r, rd, rdd = _harmonic(b, at + B_ROLL, s)
    p, pd, pdd = _harmonic(b, at + B_PITCH, s)
    w, wd, wdd = _rot_x(pos, vel, acc, b[at + B_TILT] + r, rd, rdd)
    w, wd, wdd = _rot_y(w, wd, wdd, b[at + B_TILT + 1] + p, pd, pdd)
    o = at + B_P
    v = at + B_V
    a = at + B_A
    half = 0.5 * t * t
    origin = (b[o] + b[v] * t + b[a] * half, b[o + 1] + b[v + 1] * t + b[a + 1] * half,
              b[o + 2] + b[v + 2] * t + b[a + 2] * half + z)
    origin_v = (b[v] + b[a] * t, b[v + 1] + b[a + 1] * t, b[v + 2] + b[a + 2] * t + zd)
    origin_a = (b[a], b[a + 1], b[a + 2] + zdd)
    return ((origin[0] + w[0], origin[1] + w[1], origin[2] + w[2]),
            (origin_v[0] + wd[0], origin_v[1] + wd[1], origin_v[2] + wd[2]),
            (origin_a[0] + wdd[0], origin_a[1] + wdd[1], origin_a[2] + wdd[2]))


@jit
def advance(b: np.ndarray, at: int, tau: float) -> None:
    """Move a base block's driven translation and time on by tau, s (exact under a constant a_b)."""
    for i in range(3):
        b[at + B_P + i] += b[at + B_V + i] * tau + 0.5 * b[at + B_A + i] * tau * tau
        b[at + B_V + i] += b[at + B_A + i] * tau
    b[at + B_T] += tau
