"""The tick in machine code: n ticks of the crane and its load in one compiled call (run).

A tick plans the joints over it from their commands (actuator.py), cuts it at the plans' jumps of
acceleration into pieces of constant joint accelerations, integrates the load over each piece
(stepper.py's DOPRI5 on piece_rhs), projects the state onto the rope constraint, checks it
against the divergence guard and writes a TICK record (snapshot.py): the state, and when asked,
what follows from it (fill). The live node runs n = 1, offline runs and sweeps whole blocks: the
same function, so the same numbers (docs/exactness.md).

A piece's argument array (layout A_*) carries the load model's constants, the crane's pivot,
the joints at the piece's start, their accelerations, the wind in force and whether the
anemometer rides on the boom tip. Nothing outside this module indexes it by offset: piece_args()
makes one, WIND and JOINTS name its slices. Its base block (base.py, at A_BASE) carries the
moving base; with the base still (its B_ON 0) the kernel does the arithmetic of a fixed base alone.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .actuator import (
    MAX_SEGMENTS,
    POSITION,
    VELOCITY,
    piece_accelerations,
    plan_position_into,
    plan_velocity_into,
    tick_breaks,
)
from .aero import profile_factor
from .base import B_A, B_ON, B_P, B_T, BASE_SIZE, moved, sea_state
from .base import advance as advance_base
from .crane import boom_tip
from .hook import HOOKED_STATE_SIZE, hook_derivatives, hook_project, sling_force
from .jit import jit
from .load import C_EXPONENT, C_HOOK_MASS, C_ZA, ENDS_SIZE, N_CONSTS, STATE_SIZE, LoadModel, derivatives, project
from .params import SimParams
from .rotation import matrix_to_bryant, quat_to_matrix, to_body
from .snapshot import FLOAT_OFFSET, TICK_FLOATS
from .stability import SIZE as STABILITY_SIZE
from .stability import consts as stability_consts
from .stability import fill as fill_stability
from .stepper import make_integrator

MIN_TIP_HEIGHT = 0.1
"""A boom-tip anemometer lower than this (m) is taken to be at it (the power law needs z_a > 0)."""

# A piece's argument array: [consts | R0, Z0 | q0 (4) | q0' (4) | q'' (4) | wind (3) | anemometer on the tip].
A_CRANE = N_CONSTS
A_Q = A_CRANE + 2
A_QD = A_Q + 4
A_QDD = A_QD + 4
A_WIND = A_QDD + 4
A_TIP = A_WIND + 3
A_BASE = A_TIP + 1
"""The base block (base.py's layout B_*): the moving base over the piece."""
N_ARGS = A_BASE + BASE_SIZE
WIND = slice(A_WIND, A_WIND + 3)
"""The wind in force, in a piece's argument array (args[..., WIND])."""
JOINTS = (slice(A_Q, A_Q + 4), slice(A_QD, A_QD + 4), slice(A_QDD, A_QDD + 4))
"""The joints' positions, velocities and accelerations at the piece's start, in its argument array."""

# The float offsets of a TICK record's fields (snapshot.py), for the compiled code.
R_STATE = FLOAT_OFFSET['state'][0]
R_Q = FLOAT_OFFSET['joint_positions'][0]
R_QD = FLOAT_OFFSET['joint_velocities'][0]
R_QDD = FLOAT_OFFSET['joint_accelerations'][0]
R_STEP = FLOAT_OFFSET['step'][0]
R_APPLIED_WIND = FLOAT_OFFSET['applied_wind'][0]
R_BRYANT = FLOAT_OFFSET['bryant_angles'][0]
R_TENSION = FLOAT_OFFSET['tension'][0]
R_ROPE_FORCE = FLOAT_OFFSET['rope_force'][0]
R_HOOK = FLOAT_OFFSET['hook'][0]
R_TIP = FLOAT_OFFSET['boom_tip'][0]
R_WIND = FLOAT_OFFSET['wind'][0]
R_WIND_FORCE = FLOAT_OFFSET['wind_force'][0]
R_AREA = FLOAT_OFFSET['effective_area'][0]
R_CONSTRAINT = FLOAT_OFFSET['constraint_error'][0]
R_SLACK = FLOAT_OFFSET['slack'][0]
R_BODY_VELOCITY = FLOAT_OFFSET['body_velocity'][0]
R_BASE = FLOAT_OFFSET['base_position'][0]
"""The base's driven position, velocity and acceleration (9 floats, as a base block's B_P..B_A), then its time."""
R_BASE_TIME = FLOAT_OFFSET['base_time'][0]
R_STABILITY = FLOAT_OFFSET['outrigger_reactions'][0]
"""The outrigger reactions, then the tipping margin (stability.fill's five numbers)."""
R_HOOK_STATE = FLOAT_OFFSET['hook_state'][0]
R_SLING_TENSION = FLOAT_OFFSET['sling_tension'][0]
R_SLING_FORCE = FLOAT_OFFSET['sling_force'][0]

# setup: the tick length, error control and step budget, the divergence guard, the geometry.
U_DT, U_RTOL, U_ATOL, U_MAX_STEPS, U_MASS, U_JX, U_JY, U_JZ, U_BOUND = range(9)
U_PIVOT_RADIUS, U_PIVOT_HEIGHT, U_TIP, U_RIGID, U_BASE = 9, 10, 11, 12, 13
U_STABILITY = U_BASE + BASE_SIZE
SETUP_SIZE = U_STABILITY + STABILITY_SIZE
"""U_BASE: the parameters' base block (sea state and tilt; B_ON if they move the base); U_STABILITY, the
last block: stability.py's constants."""
# out: what run() did: ticks done, the last tick's statistics, evaluations in all, where it failed.
O_DONE, O_PIECES, O_ACCEPTED, O_REJECTED, O_EVALS, O_TOTAL, O_T, O_H, O_ERR, O_NOT_FINITE, OUT_SIZE = range(11)

class Outcome(NamedTuple):
    """What run() wrote into its out array, by name."""

    done: int
    """Ticks done."""
    pieces: int
    accepted: int
    rejected: int
    evaluations: int
    """Of the last tick done."""
    total: int
    """Evaluations in all."""
    t: float
    h: float
    error_ratio: float
    """Where the integrator failed: time into the tick, step, error ratio."""
    first_not_finite: int
    """The first tick whose filled record holds a non-finite number, or -1."""

    @classmethod
    def of(cls, out: np.ndarray) -> Outcome:
        """Return the outcome in run()'s out array."""
        o = out.tolist()
        return cls(int(o[O_DONE]), int(o[O_PIECES]), int(o[O_ACCEPTED]), int(o[O_REJECTED]), int(o[O_EVALS]),
                   int(o[O_TOTAL]), o[O_T], o[O_H], o[O_ERR], int(o[O_NOT_FINITE]))


DIVERGED = -1
"""run() status: the state went non-finite or passed the energy bound (divergence.check_state says which)."""


@jit
def tip_reading_scale(tip_height: float, c: np.ndarray) -> float:
    """Return what turns a reading at the boom tip into one at the model's z_a: (z_a / z_tip)^alpha.

    The model then gives the load W (z / z_a)^alpha times this, W (z / z_tip)^alpha.
    """
    return profile_factor(c[C_ZA], max(tip_height, MIN_TIP_HEIGHT), c[C_EXPONENT])


@jit
def piece_rhs(t: float, y: np.ndarray, args: np.ndarray) -> np.ndarray:
    """Return dy/dt at time t into a piece of constant joint accelerations (layout A_*)."""
    # Tuples rather than arrays: no allocation per evaluation (the same operations).
    a0, a1, a2, a3 = args[A_QDD], args[A_QDD + 1], args[A_QDD + 2], args[A_QDD + 3]
    q = (args[A_Q] + args[A_QD] * t + 0.5 * a0 * t * t, args[A_Q + 1] + args[A_QD + 1] * t + 0.5 * a1 * t * t,
         args[A_Q + 2] + args[A_QD + 2] * t + 0.5 * a2 * t * t, args[A_Q + 3] + args[A_QD + 3] * t + 0.5 * a3 * t * t)
    qd = (args[A_QD] + a0 * t, args[A_QD + 1] + a1 * t, args[A_QD + 2] + a2 * t, args[A_QD + 3] + a3 * t)
    tip, tip_v, tip_a = boom_tip(q, qd, (a0, a1, a2, a3), args[A_CRANE], args[A_CRANE + 1])
    if args[A_BASE + B_ON] != 0.0:  # a moving base carries the tip (base.py)
        tip, tip_v, tip_a = moved(args, A_BASE, t, tip, tip_v, tip_a)
    ends = (tip[0], tip[1], tip[2], tip_v[0], tip_v[1], tip_v[2], tip_a[0], tip_a[1], tip_a[2], q[3], qd[3], a3)
    k = tip_reading_scale(tip[2], args) if args[A_TIP] != 0.0 else 1.0
    wind = (k * args[A_WIND], k * args[A_WIND + 1], k * args[A_WIND + 2])
    if args[C_HOOK_MASS] > 0.0:  # a hook block (hook.py): state of 19
        return hook_derivatives(y, args, ends, wind)[0]  # type: ignore[arg-type]
    return derivatives(y, args, ends, wind)[0]  # type: ignore[arg-type]  # the compiled kernel takes tuples


_integrate_piece = make_integrator(piece_rhs)


def tip_anemometer(params: SimParams) -> bool:
    """Tell whether the wind is read on the boom tip and carried down to the load by the profile."""
    return params.aero.profile == 'power_law' and params.aero.anemometer_mount == 'boom_tip'


def piece_args(params: SimParams, consts: np.ndarray) -> np.ndarray:
    """Return a piece's argument array: the constants, the crane and the tip flag; calm, joints zero."""
    args = np.zeros(N_ARGS)
    args[:N_CONSTS] = consts
    args[A_CRANE] = params.crane.pivot_radius
    args[A_CRANE + 1] = params.crane.pivot_height
    args[A_TIP] = float(tip_anemometer(params))
    args[A_BASE:A_BASE + BASE_SIZE] = sea_state(params)
    return args


def setup(params: SimParams, model: LoadModel, energy_bound: float) -> np.ndarray:
    """Return run()'s setup array of the parameters."""
    integ = params.integrator
    s = np.zeros(SETUP_SIZE)
    s[U_DT] = integ.dt_ns * 1e-9
    s[U_RTOL] = integ.rtol
    s[U_ATOL] = integ.atol
    s[U_MAX_STEPS] = integ.max_steps_per_tick
    s[U_MASS] = params.load.mass
    s[U_JX], s[U_JY], s[U_JZ] = model.inertia
    s[U_BOUND] = energy_bound
    s[U_PIVOT_RADIUS] = params.crane.pivot_radius
    s[U_PIVOT_HEIGHT] = params.crane.pivot_height
    s[U_TIP] = float(tip_anemometer(params))
    s[U_RIGID] = float(model.rigid)
    s[U_BASE:U_BASE + BASE_SIZE] = sea_state(params)
    s[U_STABILITY:] = stability_consts(params)
    return s


@jit
def tick(
    y: np.ndarray, q: np.ndarray, qd: np.ndarray, modes: np.ndarray, values: np.ndarray,
    limits: np.ndarray, args: np.ndarray, dt: float, h: float, rtol: float, atol: float,
    max_steps: int,
) -> tuple:
    """Advance one tick: plan the joints, cut the tick at their jumps, integrate, project.

    Args:
        y: Load state at the tick's start.
        q: Joint positions; qd: joint velocities.
        modes: Per joint HOLD, VELOCITY or POSITION (a stale velocity command passed as HOLD).
        values: Per joint commanded velocity or target.
        limits: (4, 4): min, max, max_velocity, max_acceleration per joint.
        args: A piece's argument array with the constants, crane, wind and tip flag filled in.
        dt: Tick length, s.
        h: Step to try first, s (<= 0: estimate it).
        rtol, atol, max_steps: The error control and step budget.

    Returns:
        (y, q, qd, last accelerations, next step, pieces, accepted, rejected, evaluations,
        status, t, h, error ratio): status as stepper's; on failure t, h, error ratio say where.
    """
    n_joints = q.size
    plan_dur = np.zeros((n_joints, MAX_SEGMENTS))
    plan_acc = np.zeros((n_joints, MAX_SEGMENTS))
    plan_len = np.zeros(n_joints, dtype=np.int64)
    for j in range(n_joints):
        if modes[j] == POSITION:
            plan_len[j] = plan_position_into(
                q[j], qd[j], values[j], limits[j, 2], limits[j, 3], plan_dur[j], plan_acc[j])
        else:
            command = values[j] if modes[j] == VELOCITY else 0.0
            plan_len[j] = plan_velocity_into(
                q[j], qd[j], command, limits[j, 0], limits[j, 1], limits[j, 3], plan_dur[j], plan_acc[j])
    times = tick_breaks(plan_dur, plan_len, dt)
    x = q.copy()
    v = qd.copy()
    a = np.zeros(n_joints)
    accepted = rejected = evals = 0
    pieces = times.size - 1
    for i in range(pieces):
        t0 = times[i]
        tau = times[i + 1] - t0
        piece_accelerations(t0, plan_dur, plan_acc, plan_len, a)
        for j in range(n_joints):
            args[A_Q + j] = x[j]
            args[A_QD + j] = v[j]
            args[A_QDD + j] = a[j]
        if h > 0.0:
            h = min(h, tau)
        y, acc, rej, ev, h_next, status, t_at, h_at, err = _integrate_piece(
            0.0, y, tau, args, h, rtol, atol, max_steps)
        accepted += acc
        rejected += rej
        evals += ev
        if status != 0:
            return y, x, v, a, h, pieces, accepted, rejected, evals, status, t0 + t_at, h_at, err
        h = h_next
        for j in range(n_joints):
            x[j] += v[j] * tau + 0.5 * a[j] * tau * tau
            v[j] += a[j] * tau
        if args[A_BASE + B_ON] != 0.0:
            advance_base(args, A_BASE, tau)
    for j in range(n_joints):
        if a[j] != 0.0 and abs(v[j]) < 1e-12 * limits[j, 2]:
            v[j] = 0.0  # round-off at the end of a braking segment
    tip, tip_v, tip_a = boom_tip(x, v, a, args[A_CRANE], args[A_CRANE + 1])
    if args[A_BASE + B_ON] != 0.0:
        tip, tip_v, tip_a = moved(args, A_BASE, 0.0, tip, tip_v, tip_a)
    ends = np.zeros(ENDS_SIZE)
    for i in range(3):
        ends[i] = tip[i]
        ends[3 + i] = tip_v[i]
    ends[9] = x[3]
    ends[10] = v[3]
    ends[11] = a[3]
    y = hook_project(y, args, ends) if args[C_HOOK_MASS] > 0.0 else project(y, args, ends)
    return y, x, v, a, h, pieces, accepted, rejected, evals, 0, dt, 0.0, 0.0


@jit
def state_ok(y: np.ndarray, mass: float, jx: float, jy: float, jz: float, bound: float) -> bool:
    """Return whether divergence.check_state would accept y (the same arithmetic, without the message)."""
    for i in range(y.size):
        if not math.isfinite(y[i]):
            return False
    energy = 0.5 * (
        mass * (y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
        + jx * y[10] * y[10] + jy * y[11] * y[11] + jz * y[12] * y[12]
    )
    return not energy > bound


@jit
def driven(a: np.ndarray, at: int) -> bool:
    """Tell whether the 9 floats from at (a base's driven position, velocity, acceleration) are not all zero."""
    for i in range(at, at + 9):  # noqa: SIM110 - a loop numba compiles
        if a[i] != 0.0:
            return True
    return False


@jit
def base_start(args: np.ndarray, prev: np.ndarray, base: np.ndarray, setup: np.ndarray) -> None:
    """Set the base block of args for a tick after the record prev, with base (a_b, end time) in force."""
    b = A_BASE
    for i in range(6):
        args[b + B_P + i] = prev[R_BASE + i]
    for i in range(3):
        args[b + B_A + i] = base[i]
    args[b + B_T] = prev[R_BASE_TIME]
    args[b + B_ON] = 1.0 if setup[U_BASE + B_ON] != 0.0 or driven(args, b + B_P) else 0.0


@jit
def base_record(rec: np.ndarray, args: np.ndarray, base: np.ndarray) -> None:
    """Write a tick's base into its record: where args' block left it, with base (a_b, end time)."""
    for i in range(6):
        rec[R_BASE + i] = args[A_BASE + B_P + i]
    for i in range(3):
        rec[R_BASE + 6 + i] = base[i]
    rec[R_BASE_TIME] = base[3]


_bryant = jit(matrix_to_bryant)
"""rotation.matrix_to_bryant, compiled for fill (the same function, so the same operations)."""


@jit
def fill(rec: np.ndarray, consts: np.ndarray, setup: np.ndarray) -> bool:
    """Fill what follows from a record's state, joints and applied wind; return whether all of it is finite."""
    # Copies: contiguous arrays, the types tick() gives boom_tip and derivatives (one compiled version each).
    q = rec[R_Q:R_Q + 4].copy()
    qd = rec[R_QD:R_QD + 4].copy()
    acc = rec[R_QDD:R_QDD + 4].copy()
    y = rec[R_STATE:R_STATE + STATE_SIZE].copy()
    tip, tip_v, tip_a = boom_tip(q, qd, acc, setup[U_PIVOT_RADIUS], setup[U_PIVOT_HEIGHT])
    if setup[U_BASE + B_ON] != 0.0 or driven(rec, R_BASE):
        b = setup[U_BASE:U_BASE + BASE_SIZE].copy()
        b[B_P:B_P + 9] = rec[R_BASE:R_BASE + 9]
        b[B_T] = rec[R_BASE_TIME]
        tip, tip_v, tip_a = moved(b, 0, 0.0, tip, tip_v, tip_a)
    ends = np.empty(ENDS_SIZE)
    for i in range(3):
        ends[i] = tip[i]
        ends[3 + i] = tip_v[i]
        ends[6 + i] = tip_a[i]
    ends[9] = q[3]
    ends[10] = qd[3]
    ends[11] = acc[3]
    wind = np.empty(3)
    scale = tip_reading_scale(tip[2], consts) if setup[U_TIP] != 0.0 else 1.0
    for i in range(3):
        wind[i] = scale * rec[R_APPLIED_WIND + i] if setup[U_TIP] != 0.0 else rec[R_APPLIED_WIND + i]
    sling = 0.0
    on_load = (0.0, 0.0, 0.0)
    if consts[C_HOOK_MASS] > 0.0:
        y = rec[R_STATE:R_STATE + HOOKED_STATE_SIZE]
        _, tension, u, air, force, area, dist, sling = hook_derivatives(y, consts, ends, wind)
        on_load = sling_force(y, consts, sling)
    else:
        _, tension, u, air, force, area, dist = derivatives(y, consts, ends, wind)
    rec[R_SLING_TENSION] = sling
    for i in range(3):
        rec[R_SLING_FORCE + i] = on_load[i]
    for i in range(3):
        rec[R_ROPE_FORCE + i] = -tension * u[i]
        rec[R_HOOK + i] = tip[i] + dist * u[i]
        rec[R_TIP + i] = tip[i]
        rec[R_WIND + i] = air[i]
        rec[R_WIND_FORCE + i] = force[i]
    r = quat_to_matrix((y[6], y[7], y[8], y[9]))
    psi, theta, phi = _bryant(r)
    rec[R_BRYANT] = psi
    rec[R_BRYANT + 1] = theta
    rec[R_BRYANT + 2] = phi
    rec[R_TENSION] = tension
    rec[R_AREA] = area
    rec[R_CONSTRAINT] = dist - ends[9]
    slack = tension < 0.0 if setup[U_RIGID] != 0.0 else dist <= ends[9]
    slack = slack or sling < 0.0
    rec[R_SLACK] = 1.0 if slack else 0.0
    b0, b1, b2 = to_body(r, y[3], y[4], y[5])  # the velocity in the load's frame
    rec[R_BODY_VELOCITY] = b0
    rec[R_BODY_VELOCITY + 1] = b1
    rec[R_BODY_VELOCITY + 2] = b2
    fill_stability(setup[U_STABILITY:], q, rec[R_ROPE_FORCE:R_ROPE_FORCE + 3], rec[R_TIP:R_TIP + 3],
                   rec[R_STABILITY:R_STABILITY + 5])
    checked = rec.size if setup[U_STABILITY] != 0.0 else R_STABILITY  # NaN where it is not modelled
    for i in range(checked):  # noqa: SIM110 - a loop numba compiles
        if not math.isfinite(rec[i]):
            return False
    return True


@jit
def fill_rows(rows: np.ndarray, which: np.ndarray, consts: np.ndarray, setup: np.ndarray) -> None:
    """fill() the rows of the given indices."""
    for k in which:
        fill(rows[k], consts, setup)


@jit
def run(
    start: np.ndarray, modes: np.ndarray, values: np.ndarray, winds: np.ndarray, fills: np.ndarray,
    limits: np.ndarray, args: np.ndarray, consts: np.ndarray, setup: np.ndarray, out: np.ndarray,
    records: np.ndarray, failed: np.ndarray, bases: np.ndarray,
) -> int:
    """Advance winds.shape[0] ticks from the record start, tick k with modes[k], values[k], winds[k] in force.

    Tick k's record goes into records[k]: the state, joints, next step and applied wind, and what
    follows from them (fill) if fills[k]. Stops at the first failing tick.

    Args:
        start: The record before the first tick (its state, joints and step are read).
        modes, values: (n, 4) as tick() takes them; winds: (n, 3) at the anemometer.
        fills: (n,) whether to fill tick k's record.
        limits, args: As tick()'s (args' wind is set per tick); consts: the load model's.
        setup: Layout U_*; out: layout O_* (written).
        records: (n, TICK_FLOATS), written; failed: (19,) the failing tick's state (13 without a hook block).
        bases: (n, 4): the base acceleration a_b in force over tick k (world frame, m/s^2) and
            the sim time at its end, s (base.py).

    Returns:
        0 (every tick done), a stepper status (out's O_T, O_H, O_ERR say where) or DIVERGED.
        out[O_NOT_FINITE] is the first tick whose filled record holds a non-finite number, or -1.
    """
    n = winds.shape[0]
    # Copies: contiguous arrays, the types every other caller of tick() passes (one compiled version).
    size = HOOKED_STATE_SIZE if consts[C_HOOK_MASS] > 0.0 else STATE_SIZE
    y = start[R_STATE:R_STATE + size].copy()
    q = start[R_Q:R_Q + 4].copy()
    qd = start[R_QD:R_QD + 4].copy()
    h = start[R_STEP]
    dt = setup[U_DT]
    rtol = setup[U_RTOL]
    atol = setup[U_ATOL]
    max_steps = int(setup[U_MAX_STEPS])
    total = 0
    out[O_NOT_FINITE] = -1.0
    prev = start
    for k in range(n):
        for i in range(3):
            args[A_WIND + i] = winds[k, i]
        base_start(args, prev, bases[k], setup)
        y_new, x, v, a, h_new, pieces, accepted, rejected, evals, status, t_at, h_at, err = tick(
            y, q, qd, modes[k], values[k], limits, args, dt, h, rtol, atol, max_steps)
        total += evals
        out[O_DONE] = k
        out[O_TOTAL] = total
        if status != 0:
            failed[:size] = y_new
            out[O_T] = t_at
            out[O_H] = h_at
            out[O_ERR] = err
            return status
        if not state_ok(y_new, setup[U_MASS], setup[U_JX], setup[U_JY], setup[U_JZ], setup[U_BOUND]):
            failed[:size] = y_new
            return DIVERGED
        rec = records[k]
        rec[R_STATE:R_STATE + size] = y_new
        if size == STATE_SIZE:
            rec[R_HOOK_STATE:R_HOOK_STATE + 6] = 0.0
        rec[R_Q:R_Q + 4] = x
        rec[R_QD:R_QD + 4] = v
        rec[R_QDD:R_QDD + 4] = a
        rec[R_STEP] = h_new
        rec[R_APPLIED_WIND:R_APPLIED_WIND + 3] = winds[k]
        base_record(rec, args, bases[k])
        if fills[k] and not fill(rec, consts, setup) and out[O_NOT_FINITE] < 0.0:
            out[O_NOT_FINITE] = k
        out[O_PIECES] = pieces
        out[O_ACCEPTED] = accepted
        out[O_REJECTED] = rejected
        out[O_EVALS] = evals
        y, q, qd, h = y_new, x, v, h_new
        prev = rec
    out[O_DONE] = n
    return 0


assert TICK_FLOATS > R_BASE_TIME
assert TICK_FLOATS == R_STABILITY + 5
assert TICK_FLOATS > R_SLING_TENSION and R_HOOK_STATE == R_STATE + STATE_SIZE  # one state of 19 floats
