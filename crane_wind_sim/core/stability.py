"""Outrigger reactions and the tipping margin of the crane on four pads (issue 25, item 3).

The model (quasi-static: the crane's own masses are taken at rest, only the rope's pull is dynamic):

- Forces. The weights m_k g of the carrier (its centre of mass fixed in the carrier frame, which is
  the world frame: the slew axis at its origin, the ground at z = 0), of the superstructure with its
  counterweight (centre of mass (x_s, y_s, z_s) in the slewing frame: x along the boom's horizontal
  direction, turned by the slew alpha about z) and of the boom (centre of mass at the fraction f of
  the jib length l from the pivot O2: (R0 + f l cos beta) (cos alpha, sin alpha), Z0 + f l sin beta),
  and the rope's pull on the crane at the boom tip Gamma, F = -rope_force (minus the rope's force on
  the load, so it carries the load's inertia and wind: the dynamic load). Horizontal forces are
  taken by the pads' friction at ground level, so they enter the moments, not the reactions' sum.
- Reactions. A rigid carrier on four equally stiff pads (vertical springs at (x_i, y_i, 0)): the
  reactions lie on a plane, R_i = a + b x_i + c y_i, with a, b, c from the balance of the vertical
  load and the moments about both horizontal axes through the origin,

      sum R_i = V = sum m_k g - F_z,      sum R_i x_i = M_y,      sum R_i y_i = -M_x,

  M = sum r_k x (0, 0, -m_k g) + Gamma x F. Four pads are statically indeterminate and this is the
  equal-stiffness (least-squares) solution; three are determinate. A pad may only push: while a
  reaction is negative, the most negative pad is dropped (it lifts off, R = 0) and the others
  solved again. Down to two pads the crane tips about their line: then V is shared between those
  two by where the resultant's foot falls along it (the moment about the line is not balanced:
  the crane is overturning), and the pads' sum alone still holds.
- Tipping margin. About each edge of the support polygon (pads i -> i + 1, counter-clockwise),
  the crane's own weight W (all dead weights, lumped at their common centre of mass) and the
  rope's pull F each have a moment; those that hold the crane down on the polygon's side are
  stabilising (M_s), the others overturning (M_o). The margin is min over the edges of M_s / M_o:
  with the crane's weight inside and the rope's pull outside the edge it is the factor by which the
  rope's pull could grow before the crane tips about that edge, the tipping load over the load. It
  is 1 at tipping, MAX_MARGIN where nothing overturns about any edge (or more), 0 where both do.
- The limit (stability.margin_limit, default 1 / 0.85): ASME B30.5 (and SAE J765) rate a mobile
  crane on outriggers at no more than 85 % of its tipping load (75 % on crawlers), i.e. the tipping
  load over the load at least 1 / 0.85. This margin is that ratio, so its limit is the same number.
  EN 13000 and ISO 4305 state the criterion as a factored moment balance instead (load factors on
  the hoist load and the boom); the rating by tipping load is the one a per-tick dynamic margin
  can be read against without the chart's own factors.

Assumptions: level firm ground, equally stiff pads (no ground compliance model), rigid carrier and
boom (no deflection), the crane's masses without their own inertia or wind (only the load's wind,
carried by the rope). The functions are compiled by numba (jit.py) and run in kernel.fill.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import jit
from .params import SimParams

PADS = 4
"""Outrigger pads (the record holds four reactions)."""
MAX_MARGIN = 100.0
"""The largest margin reported: where nothing overturns about any edge, or more."""

# The constants' layout (consts()): on, g, carrier (m, x, y, z), superstructure (m, x, y, z in the
# slewing frame), boom (m, fraction of the jib), pivot (R0, Z0), pads x (4), pads y (4).
K_ON, K_G = 0, 1
K_CARRIER = 2
K_SUPER = 6
K_BOOM = 10
K_PIVOT = 12
K_PADS_X = 14
K_PADS_Y = K_PADS_X + PADS
SIZE = K_PADS_Y + PADS


def consts(params: SimParams) -> np.ndarray:
    """Return the constants of the model (layout K_*) from the parameters; K_ON is 0 when it is off."""
    s = params.stability
    c = np.zeros(SIZE)
    c[K_ON] = float(s.enabled)
    c[K_G] = params.gravity
    c[K_CARRIER] = s.carrier_mass
    c[K_CARRIER + 1:K_CARRIER + 4] = s.carrier_centre_of_mass
    c[K_SUPER] = s.superstructure_mass
    c[K_SUPER + 1:K_SUPER + 4] = s.superstructure_centre_of_mass
    c[K_BOOM] = s.boom_mass
    c[K_BOOM + 1] = s.boom_centre_fraction
    c[K_PIVOT] = params.crane.pivot_radius
    c[K_PIVOT + 1] = params.crane.pivot_height
    c[K_PADS_X:K_PADS_X + PADS] = s.pads_x
    c[K_PADS_Y:K_PADS_Y + PADS] = s.pads_y
    return c


@jit
def dead_weight(c: np.ndarray, q: np.ndarray) -> tuple[float, float, float, float]:
    """Return the crane's own weight W, N, and its centre of mass (x, y, z), m, at joints q."""
    ca, sa = math.cos(q[0]), math.sin(q[0])
    g = c[K_G]
    mc, ms, mb = c[K_CARRIER], c[K_SUPER], c[K_BOOM]
    xs, ys = c[K_SUPER + 1], c[K_SUPER + 2]
    s = c[K_BOOM + 1] * q[1]
    rb = c[K_PIVOT] + s * math.cos(q[2])
    mx = mc * c[K_CARRIER + 1] + ms * (ca * xs - sa * ys) + mb * rb * ca
    my = mc * c[K_CARRIER + 2] + ms * (sa * xs + ca * ys) + mb * rb * sa
    mz = mc * c[K_CARRIER + 3] + ms * c[K_SUPER + 3] + mb * (c[K_PIVOT + 1] + s * math.sin(q[2]))
    m = mc + ms + mb
    if m <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    return m * g, mx / m, my / m, mz / m


@jit
def _plane(px: np.ndarray, py: np.ndarray, active: np.ndarray, v: float, my: float, mx: float,
           out: np.ndarray) -> bool:
    """Solve R_i = a + b x_i + c y_i over the active pads for the loads; False if singular (< 3 pads, collinear)."""
    n = sx = sy = sxx = sxy = syy = 0.0
    for i in range(PADS):
        if active[i]:
            n += 1.0
            sx += px[i]
            sy += py[i]
            sxx += px[i] * px[i]
            sxy += px[i] * py[i]
            syy += py[i] * py[i]
    # [[n, sx, sy], [sx, sxx, sxy], [sy, sxy, syy]] (a, b, c) = (v, my, -mx), by Cramer's rule.
    r0, r1, r2 = v, my, -mx
    det = n * (sxx * syy - sxy * sxy) - sx * (sx * syy - sxy * sy) + sy * (sx * sxy - sxx * sy)
    scale = max(1.0, sxx + syy) ** 2
    if n < 3.0 or abs(det) <= 1e-12 * scale:
        return False
    a = (r0 * (sxx * syy - sxy * sxy) - sx * (r1 * syy - sxy * r2) + sy * (r1 * sxy - sxx * r2)) / det
    b = (n * (r1 * syy - sxy * r2) - r0 * (sx * syy - sxy * sy) + sy * (sx * r2 - r1 * sy)) / det
    cc = (n * (sxx * r2 - r1 * sxy) - sx * (sx * r2 - r1 * sy) + r0 * (sx * sxy - sxx * sy)) / det
    for i in range(PADS):
        out[i] = a + b * px[i] + cc * py[i] if active[i] else 0.0
    return True


@jit
def reactions(c: np.ndarray, q: np.ndarray, rope_force: np.ndarray, tip: np.ndarray, out: np.ndarray) -> bool:
    """Write the pads' reactions, N, into out (4); return whether the crane stands (False: it tips).

    Args:
        c: The constants (consts()).
        q: Joint positions (slew, telescope, luff, winch).
        rope_force: The rope's force on the load, world frame, N (the crane feels minus it at the tip).
        tip: The boom tip, m.
        out: (4,) written: the reactions in pad order, 0 for a pad lifted off.
    """
    px = c[K_PADS_X:K_PADS_X + PADS]
    py = c[K_PADS_Y:K_PADS_Y + PADS]
    w, gx, gy, _ = dead_weight(c, q)
    fx, fy, fz = -rope_force[0], -rope_force[1], -rope_force[2]
    v = w - fz
    mx = -w * gy + (tip[1] * fz - tip[2] * fy)
    my = w * gx + (tip[2] * fx - tip[0] * fz)
    active = np.ones(PADS, dtype=np.bool_)
    for _ in range(PADS):
        if not _plane(px, py, active, v, my, mx, out):
            break
        worst = -1
        for i in range(PADS):
            if active[i] and out[i] < 0.0 and (worst < 0 or out[i] < out[worst]):
                worst = i
        if worst < 0:
            return True
        active[worst] = False
    # Down to two pads (or a line of them): the crane tips about the line of the two left.
    first = second = -1
    for i in range(PADS):
        if active[i]:
            if first < 0:
                first = i
            elif second < 0:
                second = i
    for i in range(PADS):
        out[i] = 0.0
    if first < 0:
        return False
    if second < 0:
        out[first] = v
        return False
    ex, ey = px[second] - px[first], py[second] - py[first]
    length2 = ex * ex + ey * ey
    x0, y0 = (my / v, -mx / v) if v != 0.0 else (px[first], py[first])
    t = ((x0 - px[first]) * ex + (y0 - py[first]) * ey) / length2 if length2 > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    out[first] = v * (1.0 - t)
    out[second] = v * t
    return False


@jit
def margin(c: np.ndarray, q: np.ndarray, rope_force: np.ndarray, tip: np.ndarray) -> float:
    """Return the tipping margin: min over the support polygon's edges of M_s / M_o (see the module doc)."""
    px = c[K_PADS_X:K_PADS_X + PADS]
    py = c[K_PADS_Y:K_PADS_Y + PADS]
    w, gx, gy, _ = dead_weight(c, q)
    fx, fy, fz = -rope_force[0], -rope_force[1], -rope_force[2]
    least = MAX_MARGIN
    for i in range(PADS):
        j = (i + 1) % PADS
        ex, ey = px[j] - px[i], py[j] - py[i]
        norm = math.sqrt(ex * ex + ey * ey)
        if norm == 0.0:
            continue
        ex /= norm
        ey /= norm
        # Holding-down moments about the edge (positive: towards the polygon's inside, on the left).
        dead = w * (ex * (gy - py[i]) - ey * (gx - px[i]))
        dx, dy, dz = tip[0] - px[i], tip[1] - py[i], tip[2]
        rope = -(ex * (dy * fz - dz * fy) + ey * (dz * fx - dx * fz))
        held = max(dead, 0.0) + max(rope, 0.0)
        tipping = max(-dead, 0.0) + max(-rope, 0.0)
        if tipping > 0.0:
            least = min(least, held / tipping)
    return least


@jit
def fill(c: np.ndarray, q: np.ndarray, rope_force: np.ndarray, tip: np.ndarray, out: np.ndarray) -> None:
    """Write the reactions (4) and the margin into out (5); NaN when the model is off."""
    if c[K_ON] == 0.0:
        for i in range(PADS + 1):
            out[i] = math.nan
        return
    reactions(c, q, rope_force, tip, out[:PADS])
    out[PADS] = margin(c, q, rope_force, tip)
