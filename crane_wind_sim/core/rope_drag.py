"""Wind on the rope: the drag along it, lumped into the forces at its two ends.

The rope is taken straight from the boom tip Gamma to its lower end E (the load's hook point, or
the hook block), of length L = |E - Gamma| and direction u = (E - Gamma)/L. At the fraction
x = s/L of the way down (s from the tip) it moves with v(x) = (1 - x) Gamma' + x E' (a straight
rope) and meets the air W(z(x)) of the wind profile at its height (the load's profile: none, or
the power law from the anemometer). By the cross-flow principle only the air's component across
the rope acts (the skin friction along it is left out), per metre

    v_n = v_r - (v_r . u) u,     v_r = W(z) - v(x) (relative) or W(z) (the paper's choice)
    w(x) = 1/2 rho C_D,rope D |v_n| v_n                                   (N/m)

A massless straight rope pinned at both ends carries a distributed load as two end forces: its
moments about the tip balance when the lower end takes

    F_E = L * integral_0^1 x w(x) dx      and the tip the rest,  F_Gamma = L * integral_0^1 w(x) dx - F_E.

F_E acts on the body at the lower end, in addition to the rope's tension along u; F_Gamma goes into
the crane (it is returned for the outputs, the crane being kinematic). The rope is not bent by the
wind in this model (its sag is of the order w L / T, small for a loaded rope), and its tension along
it is the tension at the lower end. The integrals are by 5-point Gauss-Legendre quadrature (exact for
a uniform wind on a still rope, where F_E = F_Gamma = w L / 2).
"""

from __future__ import annotations

import math

import numpy as np

from .aero import profile_factor
from .jit import jit

Vec3 = tuple[float, float, float]

_NODES = (0.04691007703066800, 0.23076534494715845, 0.5, 0.76923465505284155, 0.95308992296933200)
"""The 5-point Gauss-Legendre nodes on [0, 1]."""
_WEIGHTS = (0.11846344252809454, 0.23931433524968324, 0.28444444444444444, 0.23931433524968324,
            0.11846344252809454)
"""Their weights (summing to 1)."""


@jit
def rope_drag(
    tip: Vec3, tip_v: Vec3, end: Vec3, end_v: Vec3, wind: np.ndarray, drag: float, relative: bool,
    profile: bool, anemometer_height: float, exponent: float,
) -> tuple[Vec3, Vec3]:
    """Return the wind's drag on the rope lumped into (the force at its lower end, the force at the tip), N.

    Args:
        tip, tip_v: The boom tip and its velocity (world, m, m/s).
        end, end_v: The rope's lower end and its velocity.
        wind: Air velocity at the anemometer as the load model takes it (world, m/s).
        drag: 1/2 rho C_D,rope D, kg/m^2.
        relative: Drag of the air relative to the rope.
        profile, anemometer_height, exponent: The power-law profile (if profile) from z_a.
    """
    k = drag
    dx, dy, dz = end[0] - tip[0], end[1] - tip[1], end[2] - tip[2]
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    ux, uy, uz = dx / length, dy / length, dz / length
    lo0 = lo1 = lo2 = 0.0
    tot0 = tot1 = tot2 = 0.0
    for i in range(5):
        x = _NODES[i]
        z = tip[2] + x * dz
        f = profile_factor(z, anemometer_height, exponent) if profile else 1.0
        r0, r1, r2 = f * wind[0], f * wind[1], f * wind[2]
        if relative:
            r0 -= tip_v[0] + x * (end_v[0] - tip_v[0])
            r1 -= tip_v[1] + x * (end_v[1] - tip_v[1])
            r2 -= tip_v[2] + x * (end_v[2] - tip_v[2])
        along = r0 * ux + r1 * uy + r2 * uz
        n0, n1, n2 = r0 - along * ux, r1 - along * uy, r2 - along * uz
        s = k * math.sqrt(n0 * n0 + n1 * n1 + n2 * n2) * length * _WEIGHTS[i]
        tot0 += s * n0
        tot1 += s * n1
        tot2 += s * n2
        lo0 += x * s * n0
        lo1 += x * s * n1
        lo2 += x * s * n2
    return (lo0, lo1, lo2), (tot0 - lo0, tot1 - lo1, tot2 - lo2)
