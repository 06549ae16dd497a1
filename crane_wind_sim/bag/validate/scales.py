"""Errors and their scales: how one run is judged against another at common sample times.

Pure numerics on arrays of samples, no bag I/O; the scales and the pass test: docs/bags.md.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ...core import JOINT_NAMES
from ...core.rotation import quat_to_bryant
from ...errors import BagError

DEFAULT_TOLERANCE_PCT = 1.0
"""Default pass limit: each quantity's maximum error, percent of its scale."""
FIG10_FLOOR = 0.01
"""dX is left out where |X_rec| is below this fraction of the largest |X_rec|."""
POSITION_FLOOR_M = 0.001
ANGLE_FLOOR_DEG = 1.0
JOINT_FLOOR = 0.01
EXACT_LIMITS = {'position': 1e-9, 'orientation': 1e-7, 'tension': 1e-6, 'joint': 1e-9}
"""Largest errors of a reproduced exact replay: m, deg, N, m or rad."""


class Tolerances(NamedTuple):
    """The pass limits: a percentage of each quantity's scale, or absolute limits instead."""

    percent: float = DEFAULT_TOLERANCE_PCT
    position_m: float | None = None
    angle_deg: float | None = None
    tension_n: float | None = None

    def check(self) -> Tolerances:
        """Return self if every limit is a finite non-negative number.

        Raises:
            BagError: A limit is negative, NaN or infinite (the message names it).
        """
        for name, value in self._asdict().items():
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                msg = f'tolerance {name} must be a finite non-negative number, got {value!r}'
                raise BagError(msg)
        return self

    def limit(self, kind: str, scale: float, unit: str) -> tuple[float, str]:
        """Return the largest error a quantity of a kind may have, and how it was chosen."""
        absolute = {'position': self.position_m, 'orientation': self.angle_deg, 'tension': self.tension_n}.get(kind)
        if absolute is not None:
            return absolute, 'absolute'
        return self.percent / 100.0 * scale, f'{self.percent:g} % of the scale'


class Quantity(NamedTuple):
    """How one compared quantity fared."""

    name: str
    unit: str
    samples: int
    rms: float
    max: float
    scale: float
    scale_is: str
    """What the scale is, in words."""
    limit: float
    """The largest maximum error that passes."""
    limit_is: str

    @property
    def percent(self) -> float:
        """Return the maximum error in percent of the scale."""
        return 100.0 * self.max / self.scale

    @property
    def passed(self) -> bool:
        """Tell whether the maximum error is within the limit."""
        return self.max <= self.limit

    @property
    def kind(self) -> str:
        """Return 'position', 'orientation', 'tension' or 'joint'."""
        return self.name.split()[0]


class Variation(NamedTuple):
    """The percentage variation of X against time (the paper's Fig. 10)."""

    time_s: np.ndarray
    percent: np.ndarray
    left_out: int
    """Samples left out because |X_rec| was below FIG10_FLOOR of its peak."""

    @property
    def max_abs(self) -> float:
        """Return the largest |dX|, percent (NaN without samples)."""
        return float(np.max(np.abs(self.percent))) if self.percent.size else math.nan

    @property
    def rms(self) -> float:
        """Return the RMS of dX, percent (NaN without samples)."""
        return float(np.sqrt(np.mean(self.percent**2))) if self.percent.size else math.nan


def interpolate(times: np.ndarray, at: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """Interpolate columns sampled at times (ns) at the times at."""
    t = times.astype(float)
    return np.column_stack([np.interp(at, t, columns[:, i]) for i in range(columns.shape[1])])


def angle_deg(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Return the rotation angle between unit quaternions, row by row, deg."""
    n1 = q1 / np.linalg.norm(q1, axis=1, keepdims=True)
    n2 = q2 / np.linalg.norm(q2, axis=1, keepdims=True)
    # The chord between the nearer of +-q2 and q1 (exact for small angles, unlike arccos).
    chord = np.minimum(np.linalg.norm(n1 - n2, axis=1), np.linalg.norm(n1 + n2, axis=1))
    return np.degrees(4.0 * np.arcsin(np.clip(chord / 2.0, 0.0, 1.0)))


def quantity(name: str, unit: str, errors: np.ndarray, scale: float, scale_is: str, tol: Tolerances) -> Quantity:
    """Return how errors fared against a scale and the tolerances' limit for their kind."""
    limit, limit_is = tol.limit(name.split(maxsplit=1)[0], scale, unit)
    return Quantity(
        name, unit, int(errors.size), float(np.sqrt(np.mean(errors**2))), float(np.max(errors)),
        scale, scale_is, limit, limit_is,
    )


def variation(time_ns: np.ndarray, x_sim: np.ndarray, x_rec: np.ndarray) -> Variation:
    """Return the percentage variation of X (the paper's Fig. 10), leaving out samples near X_rec = 0."""
    peak = float(np.max(np.abs(x_rec)))
    keep = np.abs(x_rec) >= FIG10_FLOOR * peak if peak > 0.0 else np.zeros(x_rec.shape, bool)
    pct = 100.0 * (x_sim[keep] - x_rec[keep]) / x_rec[keep]
    return Variation(time_ns[keep] * 1e-9, pct, int(np.count_nonzero(~keep)))


class Side(NamedTuple):
    """One side of a comparison at common sample times: positions, orientations, tips, ..."""

    position: np.ndarray
    orientation: np.ndarray | None
    bryant: np.ndarray | None


def swing_scale(rec_p: np.ndarray, tip: np.ndarray) -> tuple[float, str]:
    """Return the swing (largest peak-to-peak of the load relative to the tip) and its description."""
    swing = float(np.max(np.ptp(rec_p - tip, axis=0)))
    return max(swing, POSITION_FLOOR_M), f'swing {swing:.4g} m about the boom tip (at least {POSITION_FLOOR_M:g})'


def tension_quantity(sim_f: np.ndarray, rec_f: np.ndarray, weight: float, tol: Tolerances) -> Quantity:
    """Return the rope force's error against the load's weight."""
    return quantity('tension', 'N', np.linalg.norm(sim_f - rec_f, axis=1), weight,
                     f"the load's weight m g = {weight:.4g} N", tol)


def joint_quantities(sim_j: np.ndarray, rec_j: np.ndarray, tol: Tolerances) -> list[Quantity]:
    """Return each joint's position error against its recorded range."""
    out = []
    for i, name in enumerate(JOINT_NAMES):
        span = float(np.ptp(rec_j[:, i]))
        unit = 'rad' if name in ('slew', 'luff') else 'm'
        out.append(quantity(
            f'joint {name}', unit, np.abs(sim_j[:, i] - rec_j[:, i]), max(span, JOINT_FLOOR),
            f'recorded range {span:.4g} {unit} (at least {JOINT_FLOOR:g})', tol,
        ))
    return out


class Judgement:
    """The quantities of one run judged against another (simulated against recorded), their overlays and dX."""

    def __init__(self, tol: Tolerances) -> None:
        self.tol = tol
        self.quantities: list[Quantity] = []
        self.overlays: dict[str, Any] = {}
        """Overlay name -> (time s, simulated, recorded), for overlay.draw."""
        self.variation: Variation | None = None
        self.wind_ticks: tuple[int, int] | None = None
        """(ticks whose wind at the load differs from the recorded load/wind, ticks compared)."""

    def pose(self, t_ns: np.ndarray, sim: Side, rec_p: np.ndarray, rec_q: np.ndarray | None,
             tip: np.ndarray) -> None:
        """Judge the position (on the swing about tip) and the orientation; take the Fig. 10 variation."""
        tol = self.tol
        scale, scale_is = swing_scale(rec_p, tip)
        self.quantities.append(
            quantity('position', 'm', np.linalg.norm(sim.position - rec_p, axis=1), scale, scale_is, tol))
        t = t_ns.astype(float)
        self.overlays['position'] = (t * 1e-9, sim.position, rec_p)
        if rec_q is not None and sim.orientation is not None:
            turn = float(np.max(angle_deg(rec_q, np.repeat(rec_q[:1], len(rec_q), axis=0))))
            self.quantities.append(quantity(
                'orientation', 'deg', angle_deg(sim.orientation, rec_q), max(turn, ANGLE_FLOOR_DEG),
                f'largest recorded rotation {turn:.4g} deg (at least {ANGLE_FLOOR_DEG:g})', tol,
            ))
            rec_b = np.array([quat_to_bryant(tuple(q)) for q in rec_q])
            self.overlays['orientation'] = (t * 1e-9, sim.bryant, rec_b)
        self.variation = variation(t, sim.position[:, 0], rec_p[:, 0])

    def tension(self, t_ns: np.ndarray, sim_f: np.ndarray, rec_f: np.ndarray, weight: float) -> None:
        """Judge the rope force against the load's weight."""
        self.quantities.append(tension_quantity(sim_f, rec_f, weight, self.tol))
        self.overlays['tension'] = (t_ns * 1e-9, np.linalg.norm(sim_f, axis=1), np.linalg.norm(rec_f, axis=1))

    def joints(self, t_ns: np.ndarray, sim_j: np.ndarray, rec_j: np.ndarray) -> None:
        """Judge each joint's position against its recorded range."""
        self.quantities += joint_quantities(sim_j, rec_j, self.tol)
        self.overlays['joints'] = (t_ns * 1e-9, sim_j, rec_j)
