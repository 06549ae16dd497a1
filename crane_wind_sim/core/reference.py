"""The kernel's tick with another integrator per piece: a reference to hold the compiled DOPRI5 against.

Simulation(params, integrator=...) ticks here (benchmarks, the integrator's own tests): the same
plans and pieces as kernel.tick, each piece integrated by the given Python integrator
(stepper.Integrator), the state projected onto the rope constraint at the end.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .actuator import POSITION, VELOCITY, Segment, advance, plan_to_position, plan_velocity, split_tick
from .crane import boom_tip
from .kernel import JOINTS, piece_rhs
from .load import LoadModel, RopeEnds
from .params import SimParams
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
    y = model.project(y, RopeEnds(tip, vel, tip_acc, q_end[3], qd_end[3], acc[3]))
    return y, q_end, qd_end, acc, h, len(pieces), accepted, rejected, evaluations

