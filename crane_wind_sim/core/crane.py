"""Crane kinematics: the boom tip (the rope's upper end) from the joints (paper section 4).

rho   = R0 + l cos(beta)
Gamma = (rho cos(alpha), rho sin(alpha), Z0 + l sin(beta))
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .jit import jit

Vec3 = tuple[float, float, float]


@jit
def boom_tip(
    q: Sequence[float] | np.ndarray,
    qd: Sequence[float] | np.ndarray,
    qdd: Sequence[float] | np.ndarray,
    pivot_radius: float,
    pivot_height: float,
) -> tuple[Vec3, Vec3, Vec3]:
    """Return the boom tip's position, velocity and acceleration in the world frame.

    Args:
        q: Joint positions (slew alpha, telescope l, luff beta, winch chi).
        qd: Joint velocities.
        qdd: Joint accelerations.
        pivot_radius: R0, m.
        pivot_height: Z0, m.

    Returns:
        (position, velocity, acceleration), m, m/s, m/s^2; exact derivatives, with the
        centripetal and Coriolis terms of slewing and luffing.
    """
    alpha, length, beta = q[0], q[1], q[2]
    da, dl, db = qd[0], qd[1], qd[2]
    dda, ddl, ddb = qdd[0], qdd[1], qdd[2]
    ca, sa = math.cos(alpha), math.sin(alpha)
    cb, sb = math.cos(beta), math.sin(beta)
    rho = pivot_radius + length * cb
    drho = dl * cb - length * sb * db
    ddrho = ddl * cb - 2.0 * dl * sb * db - length * cb * db * db - length * sb * ddb
    pos = (rho * ca, rho * sa, pivot_height + length * sb)
    vel = (drho * ca - rho * sa * da, drho * sa + rho * ca * da, dl * sb + length * cb * db)
    acc = (
        ddrho * ca - 2.0 * drho * sa * da - rho * ca * da * da - rho * sa * dda,
        ddrho * sa + 2.0 * drho * ca * da - rho * sa * da * da + rho * ca * dda,
        ddl * sb + 2.0 * dl * cb * db - length * sb * db * db + length * cb * ddb,
    )
    return pos, vel, acc
