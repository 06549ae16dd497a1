"""The swing of the rope: its angles from the vertical and their rates.

The angles are those of the parameter initial.rope_angles: the rope from the boom tip to the hook,
d = H - Gamma, is straight down turned by theta_x about world x, then by theta_y about world y,

    d / |d| = (-sin(theta_y) cos(theta_x), sin(theta_x), -cos(theta_y) cos(theta_x)),

so theta_x = asin(d_y / |d|) and theta_y = atan2(-d_x, -d_z). The rates and accelerations follow
exactly from d and its derivatives.
"""

from __future__ import annotations

import math

from .jit import jit

Vec3 = tuple[float, float, float]


@jit
def rope_direction(theta_x: float, theta_y: float) -> tuple[Vec3, Vec3, Vec3]:
    """Return the rope's unit vector and its derivatives with respect to theta_x and theta_y."""
    sx, cx = math.sin(theta_x), math.cos(theta_x)
    sy, cy = math.sin(theta_y), math.cos(theta_y)
    u = (-sy * cx, sx, -cy * cx)
    du_x = (sy * sx, cx, cy * sx)
    du_y = (-cy * cx, 0.0, sy * cx)
    return u, du_x, du_y


@jit
def rope_angles(d: Vec3, dd: Vec3, ddd: Vec3) -> tuple[float, float, float, float, float, float]:
    """Return (theta_x, theta_y, their rates, their accelerations) of the rope vector d and its derivatives.

    Args:
        d: Tip to hook, m.
        dd: Its rate, m/s.
        ddd: Its acceleration, m/s^2 (zeros if the accelerations are not wanted).
    """
    rho2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    rho = math.sqrt(rho2)
    rho_d = (d[0] * dd[0] + d[1] * dd[1] + d[2] * dd[2]) / rho
    rho_dd = (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]
              + d[0] * ddd[0] + d[1] * ddd[1] + d[2] * ddd[2] - rho_d * rho_d) / rho
    # theta_x = asin(s), s = d_y / |d|.
    s = d[1] / rho
    s_d = dd[1] / rho - d[1] * rho_d / rho2
    s_dd = (ddd[1] / rho - 2.0 * dd[1] * rho_d / rho2 - d[1] * rho_dd / rho2
            + 2.0 * d[1] * rho_d * rho_d / (rho2 * rho))
    c2 = 1.0 - s * s
    c = math.sqrt(c2)
    tx = math.asin(s)
    tx_d = s_d / c
    tx_dd = s_dd / c + s * s_d * s_d / (c2 * c)
    # theta_y = atan2(a, b), a = -d_x, b = -d_z.
    a, b = -d[0], -d[2]
    a_d, b_d = -dd[0], -dd[2]
    a_dd, b_dd = -ddd[0], -ddd[2]
    n = a * a + b * b
    num = b * a_d - a * b_d
    ty = math.atan2(a, b)
    ty_d = num / n
    ty_dd = (b * a_dd - a * b_dd) / n - num * 2.0 * (a * a_d + b * b_d) / (n * n)
    return tx, ty, tx_d, ty_d, tx_dd, ty_dd
