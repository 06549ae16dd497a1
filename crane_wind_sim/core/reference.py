"""The kernel's tick with another integrator per piece: a reference to hold the compiled DOPRI5 against.

Simulation(params, integrator=...) ticks here (benchmarks, the integrator's own tests): run() is
kernel.run's loop in Python, its tick() the same plans and pieces as kernel.tick, each piece
integrated by the given Python integrator (stepper.Integrator), the state projected onto the rope
constraint at the end.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .actuator import POSITION, VELOCITY, Segment, advance, plan_to_position, plan_velocity, split_tick
from .base import B_ON, moved
from .base import advance as advance_base
from .crane import boom_tip
from .kernel import (
    A_BASE,
    DIVERGED,
    JOINTS,
    O_ACCEPTED,
    O_DONE,
    O_EVALS,
    O_NOT_FINITE,
    O_PIECES,
    O_REJECTED,
    O_TOTAL,
    U_BOUND,
    WIND,
    base_record,
    base_start,
    fill,
    piece_rhs,
    state_ok,
)
from .load import LoadModel, RopeEnds
from .params import SimParams
from .snapshot import FLOAT_OFFSET
from .stepper import Integrator


def _plans(params: SimParams, q: Sequence[float], qd: Sequence[float], modes: Sequence[int],
           values: Sequence[float]) -> list[list[Segment]]:
    plans = []
    for j, (mode, value) in enumerate(zip(modes, values)):
        lim = params.crane.limits[j]
        if mode == POSITION:
            plans.append(plan_to_position(q[j], qd[j], value, lim.max_velocity, lim.max_acceleration))
        else:
            plans.append(plan_velocity(q[j], qd[j], value if mode == VELOCITY else 0.0, lim))
    return plans


def tick(
    integrate: Integrator, params: SimParams, model: LoadModel, y: np.ndarray, q: Sequence[float],
    qd: Sequence[float], h: float | None, modes: Sequence[int], values: Sequence[float], args: np.ndarray,
) -> tuple:
    """Return (y, q, qd, accelerations, next step, pieces, accepted, rejected, evaluations) after one tick.

    args is a piece's argument array with the wind in force set (kernel.piece_args).
    """
    integ = params.integrator
    pieces = split_tick(tuple(q), tuple(qd), _plans(params, q, qd, modes, values), integ.dt_ns * 1e-9)
    accepted = rejected = evaluations = 0
    for piece in pieces:
        args[JOINTS[0]] = piece.position
        args[JOINTS[1]] = piece.velocity
        args[JOINTS[2]] = piece.acceleration
        if h is not None:
            h = min(h, piece.duration)
        frozen = args.copy()
        y, stats = integrate(
            lambda t, s, a=frozen: piece_rhs(t, s, a), 0.0, y, piece.duration,  # type: ignore[misc]
            rtol=integ.rtol, atol=integ.atol, first_step=h, max_steps=integ.max_steps_per_tick,
        )
        h = stats.next_step
        accepted += stats.accepted
        rejected += stats.rejected
        evaluations += stats.evaluations
        if args[A_BASE + B_ON] != 0.0:
            advance_base(args, A_BASE, piece.duration)
    last = pieces[-1]
    q_end, qd_end = [], []
    for j in range(4):
        x, v = advance(last.position[j], last.velocity[j], last.acceleration[j], last.duration)
        if last.acceleration[j] != 0.0 and abs(v) < 1e-12 * params.crane.limits[j].max_velocity:
            v = 0.0
        q_end.append(x)
        qd_end.append(v)
    acc = tuple(last.acceleration)
    crane = params.crane
    tip, vel, tip_acc = boom_tip(tuple(q_end), tuple(qd_end), acc, crane.pivot_radius, crane.pivot_height)
    if args[A_BASE + B_ON] != 0.0:
        tip, vel, tip_acc = moved(args, A_BASE, 0.0, tip, vel, tip_acc)
    y = model.project(y, RopeEnds(tip, vel, tip_acc, q_end[3], qd_end[3], acc[3]))
    return y, q_end, qd_end, acc, h, len(pieces), accepted, rejected, evaluations



def _span(field: str) -> slice:
    first, n = FLOAT_OFFSET[field]
    return slice(first, first + n)


_HOOK_STATE = _span('hook_state')
_STATE, _Q, _QD, _QDD, _WIND = (_span(f) for f in ('state', 'joint_positions', 'joint_velocities',
                                                    'joint_accelerations', 'applied_wind'))
_STEP = FLOAT_OFFSET['step'][0]


def run(integrate: Integrator, params: SimParams, model: LoadModel, start: np.ndarray, modes: np.ndarray,
        values: np.ndarray, winds: np.ndarray, fills: np.ndarray, args: np.ndarray, setup: np.ndarray,
        out: np.ndarray, records: np.ndarray, failed: np.ndarray, bases: np.ndarray) -> int:
    """kernel.run with the reference integrator, tick by tick in Python (the same arguments and results)."""
    out[O_DONE] = out[O_TOTAL] = 0
    out[O_NOT_FINITE] = -1
    prev = start
    h = None if prev[_STEP] == 0.0 else float(prev[_STEP])
    mass, (jx, jy, jz), bound = params.load.mass, model.inertia, setup[U_BOUND]
    for k in range(winds.shape[0]):
        args[WIND] = winds[k]
        base_start(args, prev, bases[k], setup)
        y, q, qd, acc, h_next, pieces, accepted, rejected, evals = tick(
            integrate, params, model, prev[_STATE], prev[_Q].tolist(), prev[_QD].tolist(), h, modes[k].tolist(),
            values[k].tolist(), args)
        out[O_TOTAL] += evals
        if not state_ok(y, mass, jx, jy, jz, bound):
            failed[:y.size] = y
            return DIVERGED
        rec = records[k]
        rec[_STATE], rec[_Q], rec[_QD], rec[_QDD], rec[_STEP], rec[_WIND] = y, q, qd, acc, h_next, winds[k]
        base_record(rec, args, bases[k])
        rec[_HOOK_STATE] = 0.0  # no hook block here (Simulation refuses one)
        if fills[k] and not fill(rec, model.consts, setup) and out[O_NOT_FINITE] < 0:
            out[O_NOT_FINITE] = k
        out[O_PIECES], out[O_ACCEPTED], out[O_REJECTED], out[O_EVALS] = pieces, accepted, rejected, evals
        out[O_DONE] = k + 1
        prev, h = rec, h_next
    return 0
