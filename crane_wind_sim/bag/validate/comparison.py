"""Which samples meet: the re-simulated ticks and the recorded stamps, or two recorded runs' shared stamps."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.crane import boom_tip
from ...core.rotation import quat_to_bryant
from ...errors import BagError
from ...stamps import NS_PER_S
from .recording import Series
from .scales import Judgement, Side, Tolerances, interpolate

if TYPE_CHECKING:
    from pathlib import Path

    from .replay import Run



def _rows_at(bag: Path, topic: str, times: np.ndarray, stamps: np.ndarray, dt_ns: int) -> np.ndarray:
    """Return the row of times (one per tick, ascending) of each stamp, which must be among them."""
    rows = np.searchsorted(times, stamps)
    inside = (rows < len(times)) & (stamps % dt_ns == 0)
    bad = ~inside
    bad[inside] = times[rows[inside]] != stamps[inside]
    if bad.any():
        t = int(stamps[np.argmax(bad)])
        msg = (
            f'{bag}: {topic} stamp {t * 1e-9:.9g} s is not a tick of the simulation at'
            f' {NS_PER_S / dt_ns:g} Hz (recorded with another rate_hz? give --params)'
        )
        raise BagError(msg)
    return rows


def _tip_at(series: dict[str, Series], stamps: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Return the recorded boom tip at stamps where it was recorded at all of them, else fallback."""
    tips = series.get('boom_tip')
    if tips is None:
        return fallback
    rows = np.searchsorted(tips.time_ns, stamps)
    ok = rows < len(tips.time_ns)
    if not ok.all() or not np.array_equal(tips.time_ns[rows], stamps):
        return fallback
    return tips.values[rows]


def against_simulation(bag: Path, run: Run, series: dict[str, Series], *, dt_ns: int, weight: float,
                       reference: str | None, pose_topic: str, tol: Tolerances) -> Judgement:
    """Judge the re-simulation against the recorded series: at their stamps, or reference samples interpolated."""
    judged = Judgement(tol)
    pose = series.get('reference') if reference is not None else series.get('pose')
    if pose is not None:
        if reference is not None:
            ok = np.isfinite(pose.time_ns) & (pose.time_ns >= run.time_ns[0]) & (pose.time_ns <= run.time_ns[-1])
            pose = Series(pose.time_ns[ok], pose.log_ns[ok], pose.values[ok])
            if not pose.time_ns.size:
                msg = f'{bag}: no reference sample of {reference!r} within the simulated time'
                raise BagError(msg)
            at = pose.time_ns
            side = Side(interpolate(run.time_ns, at, run.position), interpolate(run.time_ns, at, run.orientation),
                        interpolate(run.time_ns, at, run.bryant))
            tip = interpolate(run.time_ns, at, run.tip)
        else:
            rows = _rows_at(bag, pose_topic, run.time_ns, pose.time_ns, dt_ns)
            side = Side(run.position[rows], run.orientation[rows], run.bryant[rows])
            tip = _tip_at(series, pose.time_ns, run.tip[rows])
        rec_q = pose.values[:, 3:] if pose.values.shape[1] == 7 else None
        judged.pose(pose.time_ns, side, pose.values[:, :3], rec_q, tip)
    if (tension := series.get('tension')) is not None:
        rows = _rows_at(bag, 'rope/tension', run.time_ns, tension.time_ns, dt_ns)
        judged.tension(tension.time_ns, run.force[rows], tension.values, weight)
    if (joints := series.get('joints')) is not None:
        rows = _rows_at(bag, 'joint_states', run.time_ns, joints.time_ns, dt_ns)
        judged.joints(joints.time_ns, run.joints[rows], joints.values)
    if (wind := series.get('wind')) is not None:
        rows = _rows_at(bag, 'load/wind', run.time_ns, wind.time_ns, dt_ns)
        same = np.all(np.abs(run.wind[rows] - wind.values) <= 1e-9 * (1.0 + np.abs(wind.values)), axis=1)
        judged.wind_ticks = (int(np.count_nonzero(~same)), int(same.size))
    return judged


def against_run(bag: Path, against: Path, got: dict[str, Series], want: dict[str, Series], *, params: Any,
                tol: Tolerances) -> tuple[Judgement, float]:
    """Judge a recorded run (got) against another (want) at the stamps both have; return it and the last one, s."""
    judged = Judgement(tol)
    common: list[np.ndarray] = []

    def shared(key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        if key not in got or key not in want:
            return None
        stamps, ia, ib = np.intersect1d(got[key].time_ns, want[key].time_ns, return_indices=True)
        if not stamps.size:
            msg = f'{bag} and {against}: no {key} samples at the same stamps'
            raise BagError(msg)
        common.append(stamps)
        return stamps, got[key].values[ia], want[key].values[ib]

    if (m := shared('pose')) is not None:
        stamps, a, b = m
        tip = _golden_tip(against, want, stamps, params)
        side = Side(a[:, :3], a[:, 3:], np.array([quat_to_bryant(tuple(q)) for q in a[:, 3:]]))
        judged.pose(stamps, side, b[:, :3], b[:, 3:], tip)
    if (m := shared('tension')) is not None:
        judged.tension(*m, params.load.mass * params.gravity)
    if (m := shared('joints')) is not None:
        judged.joints(*m)
    if not judged.quantities:
        msg = f'{bag} and {against}: no output they both recorded (load/pose, rope/tension, joint_states)'
        raise BagError(msg)
    return judged, max(float(s[-1]) for s in common) * 1e-9


def _golden_tip(bag: Path, series: dict[str, Series], stamps: np.ndarray, params: Any) -> np.ndarray:
    """Return the boom tip of a recorded run at stamps: recorded, else from its recorded joints."""
    nan = np.full((len(stamps), 3), np.nan)
    tip = _tip_at(series, stamps, nan)
    if not np.isnan(tip).any():
        return tip
    joints = series.get('joints')
    if joints is not None:
        rows = np.searchsorted(joints.time_ns, stamps)
        if (rows < len(joints.time_ns)).all() and np.array_equal(joints.time_ns[rows], stamps):
            crane = params.crane
            zero = (0.0,) * 4
            return np.array([boom_tip(tuple(q), zero, zero, crane.pivot_radius, crane.pivot_height)[0]
                             for q in joints.values[rows]])
    msg = f'{bag}: neither crane/boom_tip nor joint_states at every load/pose stamp: the swing cannot be measured'
    raise BagError(msg)
