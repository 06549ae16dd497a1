"""The simulation: state, held inputs, and the fixed-rate step.

Time is kept in integer nanoseconds of sim time, so that tick n is at exactly n * dt_ns.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .actuator import (
    HOLD,
    MAX_SEGMENTS,
    POSITION,
    VELOCITY,
    Piece,
    Segment,
    advance,
    piece_accelerations,
    plan_position_into,
    plan_to_position,
    plan_velocity,
    plan_velocity_into,
    split_tick,
    tick_breaks,
)
from .aero import profile_factor
from .crane import boom_tip
from .divergence import check_state, kinetic_energy_bound
from .errors import InputError, IntegrationError
from .jit import jit
from .load import (
    C_EXPONENT,
    C_ZA,
    ENDS_SIZE,
    N_CONSTS,
    STATE_SIZE,
    Forces,
    LoadModel,
    RopeEnds,
    derivatives,
    project,
)
from .params import JOINT_NAMES, SimParams
from .rotation import bryant_to_quat, matrix_to_bryant, quat_to_bryant, quat_to_matrix
from .stepper import Integrator, check, integrate, make_integrator

Vec3 = tuple[float, float, float]

ABSURD_WIND = 150.0
"""Wind speeds above this (m/s; the strongest gust ever measured is 113 m/s) are refused."""

MIN_TIP_HEIGHT = 0.1
"""A boom-tip anemometer lower than this (m) is taken to be at it (the power law needs z_a > 0)."""


# Layout of a piece's argument array:
# [consts | R0, Z0 | q0 (4) | q0' (4) | q'' (4) | wind (3) | anemometer on the boom tip (1 or 0)].
A_CRANE = N_CONSTS
A_Q = A_CRANE + 2
A_QD = A_Q + 4
A_QDD = A_QD + 4
A_WIND = A_QDD + 4
A_TIP = A_WIND + 3
N_ARGS = A_TIP + 1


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
    ends = (tip[0], tip[1], tip[2], tip_v[0], tip_v[1], tip_v[2], tip_a[0], tip_a[1], tip_a[2], q[3], qd[3], a3)
    k = tip_reading_scale(tip[2], args) if args[A_TIP] != 0.0 else 1.0
    wind = (k * args[A_WIND], k * args[A_WIND + 1], k * args[A_WIND + 2])
    return derivatives(y, args, ends, wind)[0]  # type: ignore[arg-type]  # the compiled kernel takes tuples


_integrate_piece = make_integrator(piece_rhs)


@jit
def compiled_tick(
    y: np.ndarray, q: np.ndarray, qd: np.ndarray, modes: np.ndarray, values: np.ndarray,
    limits: np.ndarray, args: np.ndarray, dt: float, h: float, rtol: float, atol: float,
    max_steps: int,
) -> tuple:
    """Advance one tick in machine code: plan the joints, cut the tick at their jumps, integrate.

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
    for j in range(n_joints):
        if a[j] != 0.0 and abs(v[j]) < 1e-12 * limits[j, 2]:
            v[j] = 0.0  # round-off at the end of a braking segment
    tip, tip_v, _ = boom_tip(x, v, a, args[A_CRANE], args[A_CRANE + 1])
    ends = np.zeros(ENDS_SIZE)
    for i in range(3):
        ends[i] = tip[i]
        ends[3 + i] = tip_v[i]
    ends[9] = x[3]
    ends[10] = v[3]
    ends[11] = a[3]
    y = project(y, args, ends)
    return y, x, v, a, h, pieces, accepted, rejected, evals, 0, dt, 0.0, 0.0


DIVERGED = -1
"""run_ticks status: the state went non-finite or passed the energy bound (check_state says which)."""


@jit
def _state_ok(y: np.ndarray, mass: float, jx: float, jy: float, jz: float, bound: float) -> bool:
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
def run_ticks(
    y: np.ndarray, q: np.ndarray, qd: np.ndarray, h: float, modes: np.ndarray, values: np.ndarray,
    winds: np.ndarray, limits: np.ndarray, args: np.ndarray, dt: float, rtol: float, atol: float,
    max_steps: int, mass: float, jx: float, jy: float, jz: float, bound: float,
    ys: np.ndarray, qs: np.ndarray, qds: np.ndarray, accs: np.ndarray,
) -> tuple:
    """Advance winds.shape[0] ticks in one compiled call: compiled_tick and the divergence guard per tick.

    Tick k holds modes[k], values[k] (as compiled_tick takes them) and the wind winds[k] in force;
    its end state goes into ys[k], qs[k], qds[k], accs[k]. Stops at the first failing tick.

    Returns:
        (ticks done, status, t, h, error ratio, next step, the failing state, pieces, accepted,
        rejected and evaluations of the last tick, evaluations in all): status 0, a stepper
        status (t, h, error ratio say where) or DIVERGED.
    """
    n = winds.shape[0]
    total = 0
    pieces = accepted = rejected = evals = 0
    for k in range(n):
        for i in range(3):
            args[A_WIND + i] = winds[k, i]
        y_new, x, v, a, h_new, pieces, accepted, rejected, evals, status, t_at, h_at, err = compiled_tick(
            y, q, qd, modes[k], values[k], limits, args, dt, h, rtol, atol, max_steps)
        total += evals
        if status != 0:
            return k, status, t_at, h_at, err, h, y_new, pieces, accepted, rejected, evals, total
        if not _state_ok(y_new, mass, jx, jy, jz, bound):
            return k, DIVERGED, 0.0, 0.0, 0.0, h, y_new, pieces, accepted, rejected, evals, total
        ys[k] = y_new
        qs[k] = x
        qds[k] = v
        accs[k] = a
        y, q, qd, h = y_new, x, v, h_new
    return n, 0, 0.0, 0.0, 0.0, h, y, pieces, accepted, rejected, evals, total


# Layout of a snapshot row (snapshot_rows): Snapshot's fields as floats, and the odometry's twist.
S_POSITION, S_ORIENTATION, S_VELOCITY, S_ANGULAR, S_BRYANT = 0, 3, 7, 10, 13
S_TENSION, S_ROPE_FORCE, S_HOOK, S_TIP, S_WIND, S_WIND_FORCE, S_AREA = 16, 17, 20, 23, 26, 29, 32
S_JOINT_POSITIONS, S_JOINT_VELOCITIES, S_CONSTRAINT, S_SLACK, S_BODY_VELOCITY = 33, 37, 41, 42, 43
SNAPSHOT_SIZE = 46


_bryant = jit(matrix_to_bryant)
"""rotation.matrix_to_bryant, compiled for snapshot_rows (the same function, so the same operations)."""


@jit
def _fill_row(
    y: np.ndarray, joint_q: np.ndarray, joint_qd: np.ndarray, joint_acc: np.ndarray, held_wind: np.ndarray,
    consts: np.ndarray, pivot_radius: float, pivot_height: float, tip_anemometer: bool, rigid: bool,
    row: np.ndarray,
) -> None:
    """Fill row (layout S_*) with what Simulation.snapshot() shows after a tick (the same operations).

    y is the state after the tick; joint_q, joint_qd, joint_acc the joints' positions, velocities
    and last accelerations; held_wind the wind in force over it.
    """
    q = np.empty(4)
    qd = np.empty(4)
    acc = np.empty(4)
    for j in range(4):
        # Simulation._ends at tau = 0, written out as it is there.
        q[j] = joint_q[j] + joint_qd[j] * 0.0 + 0.5 * joint_acc[j] * 0.0 * 0.0
        qd[j] = joint_qd[j] + joint_acc[j] * 0.0
        acc[j] = joint_acc[j]
    tip, tip_v, tip_a = boom_tip(q, qd, acc, pivot_radius, pivot_height)
    ends = np.empty(ENDS_SIZE)
    for i in range(3):
        ends[i] = tip[i]
        ends[3 + i] = tip_v[i]
        ends[6 + i] = tip_a[i]
    ends[9] = q[3]
    ends[10] = qd[3]
    ends[11] = acc[3]
    wind = np.empty(3)
    if tip_anemometer:
        scale = tip_reading_scale(tip[2], consts)
        for i in range(3):
            wind[i] = scale * held_wind[i]
    else:
        for i in range(3):
            wind[i] = held_wind[i]
    _, tension, u, air, force, area, dist = derivatives(y, consts, ends, wind)
    for i in range(3):
        row[S_POSITION + i] = y[i]
        row[S_VELOCITY + i] = y[3 + i]
        row[S_ANGULAR + i] = y[10 + i]
        row[S_ROPE_FORCE + i] = -tension * u[i]
        row[S_HOOK + i] = tip[i] + dist * u[i]
        row[S_TIP + i] = tip[i]
        row[S_WIND + i] = air[i]
        row[S_WIND_FORCE + i] = force[i]
    for i in range(4):
        row[S_ORIENTATION + i] = y[6 + i]
        row[S_JOINT_POSITIONS + i] = joint_q[i]
        row[S_JOINT_VELOCITIES + i] = joint_qd[i]
    r = quat_to_matrix((y[6], y[7], y[8], y[9]))
    psi, theta, phi = _bryant(r)
    row[S_BRYANT] = psi
    row[S_BRYANT + 1] = theta
    row[S_BRYANT + 2] = phi
    row[S_TENSION] = tension
    row[S_AREA] = area
    row[S_CONSTRAINT] = dist - ends[9]
    slack = tension < 0.0 if rigid else dist <= ends[9]
    row[S_SLACK] = 1.0 if slack else 0.0
    v0, v1, v2 = y[3], y[4], y[5]
    # interface.body_velocity: R^T v.
    row[S_BODY_VELOCITY] = r[0][0] * v0 + r[1][0] * v1 + r[2][0] * v2
    row[S_BODY_VELOCITY + 1] = r[0][1] * v0 + r[1][1] * v1 + r[2][1] * v2
    row[S_BODY_VELOCITY + 2] = r[0][2] * v0 + r[1][2] * v1 + r[2][2] * v2


@jit
def snapshot_rows(
    ys: np.ndarray, qs: np.ndarray, qds: np.ndarray, accs: np.ndarray, winds: np.ndarray,
    consts: np.ndarray, pivot_radius: float, pivot_height: float, tip_anemometer: bool, rigid: bool,
    out: np.ndarray,
) -> None:
    """Fill out[k] (layout S_*) with what Simulation.snapshot() shows after tick k (the same operations)."""
    for k in range(ys.shape[0]):
        _fill_row(ys[k], qs[k], qds[k], accs[k], winds[k], consts, pivot_radius, pivot_height, tip_anemometer,
                  rigid, out[k])


# Layout of live_tick's arrays.
L_DT, L_RTOL, L_ATOL, L_MAX_STEPS, L_MASS, L_JX, L_JY, L_JZ, L_BOUND = 0, 1, 2, 3, 4, 5, 6, 7, 8
L_PIVOT_RADIUS, L_PIVOT_HEIGHT, L_TIP, L_RIGID, SETUP_SIZE = 9, 10, 11, 12, 13
"""setup: the tick length, error control and step budget, the divergence guard, the row's geometry."""
O_H, O_PIECES, O_ACCEPTED, O_REJECTED, O_EVALS, O_T, O_H_AT, O_ERR, OUT_SIZE = 0, 1, 2, 3, 4, 5, 6, 7, 8
"""out: the step to try first (in; 0: estimate it) and next (out), the tick's statistics, where a failure was."""
ROW_NOT_FINITE = -2
"""live_tick status: the tick is done but its row holds a number that is not finite."""


@jit
def live_tick(
    y: np.ndarray, joints: np.ndarray, modes: np.ndarray, held: np.ndarray, limits: np.ndarray,
    args: np.ndarray, consts: np.ndarray, setup: np.ndarray, out: np.ndarray, y_next: np.ndarray,
    row: np.ndarray,
) -> int:
    """One tick of Simulation.advance() and the snapshot row after it, in one compiled call.

    What run_ticks does for one tick, then snapshot_rows for it: the same operations, so the same
    numbers to the last bit, for the node's per-tick path.

    Args:
        y: The load's state at the tick's start (read).
        joints: (3, 4): the joints' positions, velocities and last accelerations; the new ones
            replace them when the tick is done.
        modes: Per joint as compiled_tick takes them; held: their values, then the wind (3).
        limits, args: As compiled_tick's (args' wind is set from held).
        consts: The load model's constants; setup: layout L_*; out: layout O_*.
        y_next: The state after the tick (also when the divergence guard refuses it).
        row: The snapshot row after the tick (layout S_*), filled when it is done.

    Returns:
        0 (done), ROW_NOT_FINITE (done, but the row holds a non-finite number), a stepper status
        (out says where) or DIVERGED; on a failure joints and out's statistics are left as they were.
    """
    for i in range(3):
        args[A_WIND + i] = held[4 + i]
    values = held[:4]
    y_new, x, v, a, h_new, pieces, accepted, rejected, evals, status, t_at, h_at, err = compiled_tick(
        y, joints[0], joints[1], modes, values, limits, args, setup[L_DT], out[O_H], setup[L_RTOL],
        setup[L_ATOL], int(setup[L_MAX_STEPS]))
    y_next[:] = y_new
    if status != 0:
        out[O_T] = t_at
        out[O_H_AT] = h_at
        out[O_ERR] = err
        return status
    if not _state_ok(y_new, setup[L_MASS], setup[L_JX], setup[L_JY], setup[L_JZ], setup[L_BOUND]):
        return DIVERGED
    joints[0] = x
    joints[1] = v
    joints[2] = a
    out[O_H] = h_new
    out[O_PIECES] = pieces
    out[O_ACCEPTED] = accepted
    out[O_REJECTED] = rejected
    out[O_EVALS] = evals
    _fill_row(y_new, x, v, a, held[4:7], consts, setup[L_PIVOT_RADIUS], setup[L_PIVOT_HEIGHT],
              setup[L_TIP] != 0.0, setup[L_RIGID] != 0.0, row)
    for i in range(row.size):
        if not math.isfinite(row[i]):
            return ROW_NOT_FINITE
    return 0


def snapshot_of_row(time_ns: int, row: np.ndarray) -> Snapshot:
    """Return the Snapshot of a snapshot row (snapshot_rows) at time_ns."""
    v = row.tolist()
    return Snapshot(
        time_ns=time_ns,
        position=(v[0], v[1], v[2]),
        orientation=(v[3], v[4], v[5], v[6]),
        velocity=(v[7], v[8], v[9]),
        angular_velocity=(v[10], v[11], v[12]),
        bryant_angles=(v[13], v[14], v[15]),
        tension=v[16],
        rope_force=(v[17], v[18], v[19]),
        hook=(v[20], v[21], v[22]),
        boom_tip=(v[23], v[24], v[25]),
        wind=(v[26], v[27], v[28]),
        wind_force=(v[29], v[30], v[31]),
        effective_area=v[32],
        joint_positions=(v[33], v[34], v[35], v[36]),
        joint_velocities=(v[37], v[38], v[39], v[40]),
        constraint_error=v[41],
        slack=v[42] != 0.0,
    )


class TickBatch(NamedTuple):
    """What Simulation.advance_ticks did: the state after each tick and what was in force over it."""

    start_ns: int
    """Sim time before the first tick, ns; tick k ends at start_ns + (k + 1) * dt_ns."""
    dt_ns: int
    states: np.ndarray
    """(n, 13): the load's state after each tick."""
    joint_positions: np.ndarray
    """(n, 4) after each tick."""
    joint_velocities: np.ndarray
    """(n, 4) after each tick."""
    joint_accelerations: np.ndarray
    """(n, 4): the last piece's accelerations of each tick."""
    winds: np.ndarray
    """(n, 3): the wind in force over each tick (at the anemometer, before a profile)."""
    evaluations: int
    """Right-hand-side evaluations in all."""

    def times_ns(self) -> np.ndarray:
        """Return the sim time after each tick, ns (int64)."""
        return self.start_ns + self.dt_ns * np.arange(1, self.states.shape[0] + 1, dtype=np.int64)


class HeldInputs(NamedTuple):
    """The inputs in force over each of n ticks, as compiled_tick takes them."""

    modes: np.ndarray
    """(n, 4) int64: HOLD, VELOCITY or POSITION per joint (a stale velocity command is HOLD)."""
    values: np.ndarray
    """(n, 4): commanded velocity or target per joint, clamped to the limits."""
    winds: np.ndarray
    """(n, 3): the wind in force at the anemometer, world frame, m/s (after the stale policy)."""


class Snapshot(NamedTuple):
    """Everything the simulation shows at one instant (SI units, world frame unless stated)."""

    time_ns: int
    position: Vec3
    """Centre of mass, m."""
    orientation: tuple[float, float, float, float]
    """Unit quaternion (w, x, y, z), body to world."""
    velocity: Vec3
    """Centre-of-mass velocity, m/s."""
    angular_velocity: Vec3
    """Body frame, rad/s."""
    bryant_angles: Vec3
    """(Psi, theta, Phi), rad."""
    tension: float
    """Rope tension, N (negative: a rigid rope would go slack)."""
    rope_force: Vec3
    """The rope's force on the load, N."""
    hook: Vec3
    """Hook point, m."""
    boom_tip: Vec3
    """The rope's upper end, m."""
    wind: Vec3
    """Air velocity at the load, m/s."""
    wind_force: Vec3
    """Wind force on the load, N."""
    effective_area: float
    """Area projected across the relative wind, m^2."""
    joint_positions: tuple[float, float, float, float]
    joint_velocities: tuple[float, float, float, float]
    constraint_error: float
    """|d| - chi, m (the rope's stretch for the elastic model)."""
    slack: bool
    """The rope is slack (elastic) or would have to push (rigid)."""


class TickStats(NamedTuple):
    """What the integrator did in the last tick."""

    pieces: int
    accepted: int
    rejected: int
    evaluations: int


class InputStatus(NamedTuple):
    """Ages and states of the held inputs."""

    wind_age: float | None
    """Seconds since the last wind input, None if none yet."""
    wind_stale: bool
    command_modes: tuple[str, ...]
    """Per joint: 'velocity', 'position' or 'hold'."""
    command_stale: tuple[bool, ...]
    """Per joint: a velocity command timed out and fell to zero."""


class Applied(NamedTuple):
    """What a tick feeds the physics: the joints' commands and the wind, as they act.

    Per joint one of velocity and position is a number and the other NaN: a velocity command
    (after clamping; 0 for a joint never commanded or whose velocity command timed out) or a
    position target (after clamping). The wind is the held one after the stale policy, at the
    anemometer (before the height profile), world frame, m/s.
    """

    velocity: tuple[float, ...]
    position: tuple[float, ...]
    wind: Vec3

    def same_commands(self, other: Applied | None) -> bool:
        """Tell whether other holds the same joint commands (NaN equal to NaN)."""
        return other is not None and _same(self.velocity, other.velocity) and _same(self.position, other.position)

    def same_wind(self, other: Applied | None) -> bool:
        """Tell whether other holds the same wind."""
        return other is not None and _same(self.wind, other.wind)

    def same_as(self, other: Applied | None) -> bool:
        """Tell whether other holds the same numbers (NaN equal to NaN)."""
        return self.same_commands(other) and self.same_wind(other)


def _same(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))


def check_applied(applied: Applied) -> Applied:
    """Return applied if the physics can take it.

    Raises:
        InputError: A joint has not exactly one of a finite velocity and a finite position,
            or the wind is not finite or absurd; the message names which.
    """
    if len(applied.velocity) != len(JOINT_NAMES) or len(applied.position) != len(JOINT_NAMES):
        msg = (
            f'applied inputs need {len(JOINT_NAMES)} velocities and positions'
            f' ({", ".join(JOINT_NAMES)}), got {len(applied.velocity)} and {len(applied.position)}'
        )
        raise InputError(msg)
    for name, v, x in zip(JOINT_NAMES, applied.velocity, applied.position):
        if math.isfinite(v) == math.isfinite(x) or math.isinf(v) or math.isinf(x):
            msg = f'applied {name}: velocity {v!r} and position {x!r}; exactly one must be finite'
            raise InputError(msg)
    _check_finite('applied wind', applied.wind)
    if math.hypot(*applied.wind) > ABSURD_WIND:
        msg = f'applied wind speed {math.hypot(*applied.wind):.6g} m/s is absurd (limit {ABSURD_WIND:g} m/s)'
        raise InputError(msg)
    return applied


@dataclass
class _Command:
    mode: str = 'hold'
    value: float = 0.0
    time_ns: int = 0


_JOINT_INDEX = {name: j for j, name in enumerate(JOINT_NAMES)}


def joint_index(joint: int | str) -> int:
    """Return the index of a joint given by name or index.

    Raises:
        InputError: The joint is unknown.
    """
    if isinstance(joint, str):
        j = _JOINT_INDEX.get(joint)
        if j is None:
            msg = f'unknown joint {joint!r} (known: {", ".join(JOINT_NAMES)})'
            raise InputError(msg)
        return j
    if not 0 <= joint < len(JOINT_NAMES):
        msg = f'joint index {joint} out of range 0..{len(JOINT_NAMES) - 1}'
        raise InputError(msg)
    return joint


def _stale(now_ns: int, since_ns: int, timeout: float) -> bool:
    """Tell whether an input held since since_ns is stale at now_ns (timeout 0: never).

    Ages are compared in integer ns: an input exactly timeout old is not yet stale.
    """
    return timeout > 0.0 and now_ns - since_ns > round(timeout * 1e9)


STALE_MARGIN_NS = 1_000
"""How long before its timeout an input is looked at again by plan_ticks (far above the rounding of the age)."""


def _tip_anemometer(params: SimParams) -> bool:
    return params.aero.profile == 'power_law' and params.aero.anemometer_mount == 'boom_tip'


def piece_args(params: SimParams, consts: np.ndarray) -> np.ndarray:
    """Return a piece's argument array (layout A_*): the constants, the crane and the tip flag; calm, joints zero."""
    args = np.zeros(N_ARGS)
    args[:N_CONSTS] = consts
    args[A_CRANE] = params.crane.pivot_radius
    args[A_CRANE + 1] = params.crane.pivot_height
    args[A_TIP] = float(_tip_anemometer(params))
    return args


def command_arrays(applied: Applied) -> tuple[list[int], list[float]]:
    """Return compiled_tick's modes and values of applied inputs (a velocity of 0 plans as HOLD does)."""
    modes: list[int] = []
    values: list[float] = []
    for command, target in zip(applied.velocity, applied.position):
        if math.isfinite(target):
            modes.append(POSITION)
            values.append(target)
        else:
            modes.append(VELOCITY)
            values.append(command)
    return modes, values


def _check_finite(what: str, values: tuple[float, ...]) -> None:
    for v in values:
        if not math.isfinite(v):
            msg = f'{what} is not finite: {list(values)!r}'
            raise InputError(msg)


@dataclass
class _Live:
    """advance_row's arrays, made once per parameters: live_tick's arguments."""

    applied: Applied | None
    """What modes and held hold."""
    modes: np.ndarray
    held: np.ndarray
    joints: np.ndarray
    args: np.ndarray
    setup: np.ndarray
    out: np.ndarray
    y_next: np.ndarray
    q: list[float] | None = None
    """The joint positions joints holds (the list the last live tick made)..."""
    qd: list[float] | None = None
    """... and velocities."""
    h: float = 0.0
    """The step out holds to try first."""


class Simulation:
    """The crane, the rope and the load, advanced one fixed tick at a time."""

    def __init__(self, params: SimParams, *, integrator: Integrator = integrate) -> None:
        """Build the simulation at its initial state.

        Args:
            params: The parameters.
            integrator: What integrates each piece of a tick; stepper.integrate (DOPRI5) unless
                a reference integrator is wanted (benchmarks).
        """
        self._integrate = integrator
        self.set_params(params)
        self.reset()

    @property
    def params(self) -> SimParams:
        """Return the parameters in force."""
        return self._params

    @property
    def model(self) -> LoadModel:
        """Return the load's equations of motion."""
        return self._model

    @property
    def time_ns(self) -> int:
        """Return the sim time, ns."""
        return self._time_ns

    @property
    def state(self) -> np.ndarray:
        """Return a copy of the load's state vector (see load.py)."""
        return self._y.copy()

    @property
    def last_tick(self) -> TickStats:
        """Return the integrator's statistics of the last tick."""
        return self._stats

    @property
    def joints(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Return the joint positions and velocities now, JOINT_NAMES order (rad, m, rad/s, m/s)."""
        return tuple(self._q), tuple(self._qd)

    @property
    def energy_bound(self) -> float:
        """Return the divergence guard's kinetic-energy bound of the parameters, J (divergence.py)."""
        return self._energy_bound

    def set_params(self, params: SimParams) -> None:
        """Use new parameters from the next tick on, keeping the state.

        Structural changes (load, initial state) need reset() to take their full effect.
        """
        self._params = params
        self._model = LoadModel(params)
        self._tip_anemometer = _tip_anemometer(params)
        self._energy_bound = kinetic_energy_bound(params, max_wind=ABSURD_WIND, min_tip_height=MIN_TIP_HEIGHT)
        self._limits = np.array(
            [(lim.min, lim.max, lim.max_velocity, lim.max_acceleration) for lim in params.crane.limits]
        )
        self._max_velocity = [lim.max_velocity for lim in params.crane.limits]
        self._applied_cache: tuple[int, int, int | None, Applied] | None = None
        """(inputs set, sim time, time to look again or None, applied()) of the last applied()."""
        self._live: _Live | None = None

    def reset(self) -> None:
        """Return to the initial state at time 0, with no inputs held."""
        p = self._params
        self._time_ns = 0
        self._q = [p.crane.initial_slew, p.crane.initial_telescope, p.crane.initial_luff, p.rope.length]
        self._qd = [0.0, 0.0, 0.0, 0.0]
        self._commands = [_Command() for _ in JOINT_NAMES]
        self._wind: Vec3 = (0.0, 0.0, 0.0)
        self._wind_time_ns: int | None = None
        self._inputs_set = 0
        self._applied_cache = None
        self._h: float | None = None
        self._stats = TickStats(0, 0, 0, 0)
        self._now: tuple[tuple[float, ...], Vec3] | None = None
        ends = self._ends_at_rest()
        tx, ty = p.initial.rope_angles
        # The rope turned from straight down by tx about world x, then by ty about world y.
        rope = (-math.sin(ty) * math.cos(tx), math.sin(tx), -math.cos(ty) * math.cos(tx))
        hook = tuple(ends.tip[i] + ends.length * rope[i] for i in range(3))
        quat = bryant_to_quat(*p.initial.bryant_angles)
        r = quat_to_matrix(quat)
        h = p.load.hook_offset
        rh = [sum(r[i][k] * h[k] for k in range(3)) for i in range(3)]  # type: ignore[index,misc]
        y = np.zeros(STATE_SIZE)
        y[0:3] = [hook[i] - rh[i] for i in range(3)]
        y[6:10] = quat
        y[10:13] = p.initial.angular_velocity
        self._y = self._model.project(y, ends)

    def _ends_at_rest(self) -> RopeEnds:
        p = self._params.crane
        tip, vel, acc = boom_tip(tuple(self._q), tuple(self._qd), (0.0,) * 4, p.pivot_radius, p.pivot_height)
        return RopeEnds(tip, vel, acc, self._q[3], self._qd[3], 0.0)

    # Inputs ------------------------------------------------------------------------------

    def set_wind(self, velocity: Vec3) -> None:
        """Hold a wind vector measured at the anemometer, world frame, m/s (where the air goes).

        Raises:
            InputError: A component is not finite or the speed is absurd.
        """
        vel = (float(velocity[0]), float(velocity[1]), float(velocity[2]))
        _check_finite('wind velocity', vel)
        speed = math.hypot(*vel)
        if speed > ABSURD_WIND:
            msg = f'wind speed {speed:.6g} m/s is absurd (limit {ABSURD_WIND:g} m/s)'
            raise InputError(msg)
        self._wind = vel
        self._wind_time_ns = self._time_ns
        self._inputs_set += 1

    def set_wind_speed(self, speed: float) -> None:
        """Hold a wind speed, m/s, blowing towards the parameter wind.direction.

        Raises:
            InputError: The speed is negative, not finite or absurd.
        """
        speed = float(speed)
        _check_finite('wind speed', (speed,))
        if speed < 0.0:
            msg = f'wind speed must not be negative, got {speed!r} m/s'
            raise InputError(msg)
        direction = self._params.inputs.wind_direction
        self.set_wind((speed * math.cos(direction), speed * math.sin(direction), 0.0))

    def command_velocity(self, joint: int | str, velocity: float) -> float:
        """Command a joint's velocity; return the command after clamping to the speed limit.

        Raises:
            InputError: Unknown joint or a non-finite value.
        """
        j = joint_index(joint)
        velocity = float(velocity)
        if not math.isfinite(velocity):  # the text only when it is needed: this runs for every command
            _check_finite(f'{JOINT_NAMES[j]} velocity command', (velocity,))
        vmax = self._max_velocity[j]
        clamped = min(vmax, max(-vmax, velocity))
        self._commands[j] = _Command('velocity', clamped, self._time_ns)
        self._inputs_set += 1
        return clamped

    def command_position(self, joint: int | str, position: float) -> float:
        """Set a joint's target position; return it after clamping to the position limits.

        Raises:
            InputError: Unknown joint or a non-finite value.
        """
        j = joint_index(joint)
        position = float(position)
        if not math.isfinite(position):  # the text only when it is needed: this runs for every command
            _check_finite(f'{JOINT_NAMES[j]} position command', (position,))
        lim = self._params.crane.limits[j]
        clamped = min(lim.max, max(lim.min, position))
        self._commands[j] = _Command('position', clamped, self._time_ns)
        self._inputs_set += 1
        return clamped

    def input_status(self) -> InputStatus:
        """Return the ages and states of the held inputs."""
        inputs = self._params.inputs
        if self._wind_time_ns is None:
            wind_age = None
            wind_stale = inputs.wind_timeout > 0.0
        else:
            wind_age = (self._time_ns - self._wind_time_ns) * 1e-9
            wind_stale = _stale(self._time_ns, self._wind_time_ns, inputs.wind_timeout)
        stale = [cmd.mode == 'velocity' and _stale(self._time_ns, cmd.time_ns, inputs.command_timeout)
                 for cmd in self._commands]
        return InputStatus(
            wind_age, wind_stale, tuple(c.mode for c in self._commands), tuple(stale)
        )

    def applied(self) -> Applied:
        """Return what the next tick feeds the physics from the held inputs (see Applied).

        The same object again while nothing can have changed it: no input set since, and no
        held input come of age to go stale (the times plan_ticks looks again at).
        """
        cache = self._applied_cache
        now = self._time_ns
        if (cache is not None and cache[0] == self._inputs_set and cache[1] <= now
                and (cache[2] is None or now < cache[2])):
            return cache[3]
        modes, values, wind, recheck = self._held()
        velocity = tuple(math.nan if m == POSITION else v if m == VELOCITY else 0.0 for m, v in zip(modes, values))
        position = tuple(v if m == POSITION else math.nan for m, v in zip(modes, values))
        applied = Applied(velocity, position, wind)
        self._applied_cache = (self._inputs_set, now, recheck, applied)
        return applied

    def _wind_in_force(self, status: InputStatus) -> Vec3:
        if status.wind_stale and self._params.inputs.wind_stale_policy == 'zero':
            return (0.0, 0.0, 0.0)
        return self._wind

    def _model_wind(self, wind: Vec3, ends: RopeEnds) -> Vec3:
        """Return the held wind as the load model takes it (see tip_reading_scale)."""
        if not self._tip_anemometer:
            return wind
        k = tip_reading_scale(ends.tip[2], self._model.consts)
        return (k * wind[0], k * wind[1], k * wind[2])

    def boom_tip_wind(self) -> Vec3:
        """Return the wind in force at the boom tip's height now, world frame, m/s.

        The held wind (after the stale policy) if the anemometer is on the tip or there is no
        profile; with a fixed anemometer, the power law from its height to the tip's.
        """
        wind = self.applied().wind  # the held wind after the stale policy
        aero = self._params.aero
        if aero.profile != 'power_law' or aero.anemometer_mount == 'boom_tip':
            return wind
        k = profile_factor(self._ends_at_rest().tip[2], aero.anemometer_height, aero.profile_exponent)
        return (k * wind[0], k * wind[1], k * wind[2])

    def _plans(self, modes: Sequence[int], values: Sequence[float]) -> list[list[Segment]]:
        plans = []
        for j, (mode, value) in enumerate(zip(modes, values)):
            lim = self._params.crane.limits[j]
            x, v = self._q[j], self._qd[j]
            if mode == POSITION:
                plans.append(plan_to_position(x, v, value, lim.max_velocity, lim.max_acceleration))
            else:
                plans.append(plan_velocity(x, v, value if mode == VELOCITY else 0.0, lim))
        return plans

    # Stepping ----------------------------------------------------------------------------

    def _ends(self, piece: Piece, tau: float) -> RopeEnds:
        crane = self._params.crane
        acc = piece.acceleration
        q = tuple(piece.position[j] + piece.velocity[j] * tau + 0.5 * acc[j] * tau * tau for j in range(4))
        qd = tuple(piece.velocity[j] + acc[j] * tau for j in range(4))
        tip, vel, tip_acc = boom_tip(q, qd, tuple(acc), crane.pivot_radius, crane.pivot_height)
        return RopeEnds(tip, vel, tip_acc, q[3], qd[3], acc[3])

    def step(self, applied: Applied | None = None) -> Snapshot:
        """Advance one tick of 1/rate_hz with the inputs held; return the new snapshot.

        Args:
            applied: What the tick feeds the physics instead of the held inputs (a replay of a
                run's applied inputs, checked with check_applied); None: self.applied().

        Raises:
            IntegrationError: The integrator failed; the state is left as it was. A
                DivergenceError if the state went non-finite or passed the energy bound.
        """
        self.advance(applied)
        return self.snapshot()

    def advance(self, applied: Applied | None = None) -> None:
        """Advance one tick of 1/rate_hz with the inputs held, without making a snapshot.

        Args:
            applied: As for step().

        Raises:
            IntegrationError: The integrator failed; the state is left as it was. A
                DivergenceError if the state went non-finite or passed the energy bound.
        """
        p = self._params
        dt_ns = p.integrator.dt_ns
        args = self._args()
        if applied is None:
            modes, values, wind, _ = self._held()
        else:
            modes, values = command_arrays(applied)
            wind = applied.wind
        args[A_WIND:A_WIND + 3] = wind
        try:
            if self._integrate is integrate:
                y, q, qd, acc, h, pieces, accepted, rejected, evaluations = self._tick_compiled(modes, values, args)
            else:
                y, q, qd, acc, h, pieces, accepted, rejected, evaluations = self._tick_python(modes, values, args)
        except ZeroDivisionError:  # compiled code raises it where NumPy would give inf or nan
            msg = f'the integrator divided by zero in the tick at t = {self._time_ns * 1e-9:.6g} s'
            raise IntegrationError(msg) from None
        # The divergence guard: a non-finite state, or more kinetic energy than possible.
        check_state(y, p.load.mass, self._model.inertia, self._energy_bound, (self._time_ns + dt_ns) * 1e-9)
        self._y = y
        self._q, self._qd = q, qd
        self._h = h
        self._time_ns += dt_ns
        self._stats = TickStats(pieces, accepted, rejected, evaluations)
        self._now = (acc, wind)

    def advance_row(self, row: np.ndarray, applied: Applied | None = None) -> bool:
        """advance(), and the snapshot row after the tick into row, in one compiled call.

        The node's per-tick path: the same numbers as advance() and then snapshot() (a snapshot
        row, layout S_*; snapshot_of_row gives that Snapshot), at a fraction of the cost.

        Args:
            row: (SNAPSHOT_SIZE,) float64, filled when the tick is done.
            applied: As for step(); None: self.applied().

        Returns:
            Whether every number of the row is finite (the tick is done either way).

        Raises:
            IntegrationError: As advance(); the state is then left as it was.
        """
        live = self._live if self._live is not None else self._make_live()
        if applied is None:
            applied = self.applied()
        if applied is not live.applied:
            modes, values = command_arrays(applied)
            live.modes[:] = modes
            live.held[:4] = values
            live.held[4:] = applied.wind
            live.applied = applied
        joints, out = live.joints, live.out
        if self._q is not live.q or self._qd is not live.qd:  # set by another path since the last live tick
            joints[0] = self._q
            joints[1] = self._qd
        h = 0.0 if self._h is None else self._h
        if h != live.h:
            out[O_H] = live.h = h
        try:
            status = live_tick(self._y, joints, live.modes, live.held, self._limits, live.args, self._model.consts,
                               live.setup, out, live.y_next, row)
        except ZeroDivisionError:  # compiled code raises it where NumPy would give inf or nan
            msg = f'the integrator divided by zero in the tick at t = {self._time_ns * 1e-9:.6g} s'
            raise IntegrationError(msg) from None
        if status > 0:
            integ = self._params.integrator
            check(status, self._time_ns * 1e-9 + out[O_T], out[O_H_AT], out[O_ERR], integ.max_steps_per_tick)
        dt_ns = self._params.integrator.dt_ns
        if status == DIVERGED:
            check_state(live.y_next, self._params.load.mass, self._model.inertia, self._energy_bound,
                        (self._time_ns + dt_ns) * 1e-9)
        if status > 0 or status == DIVERGED:  # what check and check_state raise for; never reached
            msg = f'tick status {status} at t = {self._time_ns * 1e-9:.9g} s'
            raise IntegrationError(msg)
        self._y, live.y_next = live.y_next, self._y
        q, qd, acc = joints.tolist()
        o = out.tolist()
        self._q = live.q = q
        self._qd = live.qd = qd
        self._h = live.h = o[O_H]
        self._time_ns += dt_ns
        self._stats = TickStats(int(o[O_PIECES]), int(o[O_ACCEPTED]), int(o[O_REJECTED]), int(o[O_EVALS]))
        self._now = (tuple(acc), applied.wind)
        return status != ROW_NOT_FINITE

    def _make_live(self) -> _Live:
        """Return advance_row's arrays for the parameters in force."""
        if self._integrate is not integrate:
            msg = 'advance_row needs the default integrator (stepper.integrate)'
            raise ValueError(msg)
        p = self._params
        integ = p.integrator
        setup = np.zeros(SETUP_SIZE)
        setup[L_DT] = integ.dt_ns * 1e-9
        setup[L_RTOL] = integ.rtol
        setup[L_ATOL] = integ.atol
        setup[L_MAX_STEPS] = integ.max_steps_per_tick
        setup[L_MASS] = p.load.mass
        setup[L_JX], setup[L_JY], setup[L_JZ] = self._model.inertia
        setup[L_BOUND] = self._energy_bound
        setup[L_PIVOT_RADIUS] = p.crane.pivot_radius
        setup[L_PIVOT_HEIGHT] = p.crane.pivot_height
        setup[L_TIP] = float(self._tip_anemometer)
        setup[L_RIGID] = float(self._model.rigid)
        self._live = _Live(
            None, np.zeros(len(JOINT_NAMES), dtype=np.int64), np.zeros(len(JOINT_NAMES) + 3),
            np.zeros((3, len(JOINT_NAMES))), self._args(), setup, np.zeros(OUT_SIZE), np.empty(STATE_SIZE),
        )
        return self._live

    def _args(self) -> np.ndarray:
        """Return a piece's argument array with the constants, the crane and the tip flag filled in."""
        return piece_args(self._params, self._model.consts)

    def _held(self) -> tuple[list[int], list[float], Vec3, int | None]:
        """Return the joint commands and the wind in force now, and a time before which none goes stale.

        The commands as compiled_tick takes them (modes HOLD, VELOCITY or POSITION, a stale
        velocity command HOLD; values), the wind after the stale policy; input_status() in one
        pass, with what plan_ticks needs to know when to look again (None: not before a new input).
        """
        inputs = self._params.inputs
        now = self._time_ns
        timeout = inputs.command_timeout
        recheck: int | None = None
        modes: list[int] = []
        values: list[float] = []
        for cmd in self._commands:
            mode = HOLD
            if cmd.mode == 'position':
                mode = POSITION
            elif cmd.mode == 'velocity' and not _stale(now, cmd.time_ns, timeout):
                mode = VELOCITY
                if timeout > 0.0:
                    at = cmd.time_ns + math.floor(timeout * 1e9) - STALE_MARGIN_NS
                    recheck = at if recheck is None else min(recheck, at)
            modes.append(mode)
            values.append(cmd.value)
        wind = self._wind
        timeout = inputs.wind_timeout
        if self._wind_time_ns is None:
            wind_stale = timeout > 0.0
        else:
            wind_stale = _stale(now, self._wind_time_ns, timeout)
            if timeout > 0.0 and not wind_stale:
                at = self._wind_time_ns + math.floor(timeout * 1e9) - STALE_MARGIN_NS
                recheck = at if recheck is None else min(recheck, at)
        if wind_stale and inputs.wind_stale_policy == 'zero':
            wind = (0.0, 0.0, 0.0)
        return modes, values, wind, recheck

    def plan_ticks(self, n: int, before_tick: Callable[[int], object] | None = None) -> HeldInputs:
        """Return the inputs in force over the next n ticks, applying tick k's inputs first.

        The input side of advance() for n ticks, without integrating: before_tick(k) is called
        with the sim time at tick k's start (time_ns reads it), to apply what arrives by then
        (set_wind, command_velocity, ...); then the held inputs, their ages and staleness give
        tick k's row. If before_tick(k) returns False, the plan ends before tick k (k rows).
        Afterwards the time is back where it was, the inputs are held as after the last call:
        advance_ticks(plan) then runs the ticks.
        """
        dt_ns = self._params.integrator.dt_ns
        start = self._time_ns
        modes = np.empty((n, len(JOINT_NAMES)), dtype=np.int64)
        values = np.empty((n, len(JOINT_NAMES)))
        winds = np.empty((n, 3))
        seen = -1
        recheck: int | None = None
        first = 0
        row: tuple[np.ndarray, np.ndarray, Vec3] | None = None
        try:
            for k in range(n):
                t = start + k * dt_ns
                self._time_ns = t
                if before_tick is not None and before_tick(k) is False:
                    n = k
                    break
                if row is None or seen != self._inputs_set or (recheck is not None and t >= recheck):
                    if row is not None:
                        modes[first:k], values[first:k], winds[first:k] = row
                    held_modes, held_values, held_wind, recheck = self._held()
                    row = (np.array(held_modes), np.array(held_values), held_wind)
                    seen = self._inputs_set
                    first = k
            if row is not None:
                modes[first:n], values[first:n], winds[first:n] = row
        finally:
            self._time_ns = start
        return HeldInputs(modes[:n], values[:n], winds[:n])

    def advance_ticks(self, held: HeldInputs) -> TickBatch:
        """Advance len(held.winds) ticks in one compiled call, tick k with held's row k in force.

        The same numbers as advance() tick by tick with the same inputs, to the last bit
        (test/core/test_batch.py); the held inputs themselves are not changed (plan_ticks
        applies them). Needs the compiled core (numba) and the default integrator.

        Raises:
            IntegrationError: The integrator failed, or a DivergenceError; the simulation then
                stands at the start of the failing tick, with the ticks before it done.
        """
        if self._integrate is not integrate:
            msg = 'advance_ticks needs the default integrator (stepper.integrate)'
            raise ValueError(msg)
        p = self._params
        integ = p.integrator
        dt_ns = integ.dt_ns
        n = held.winds.shape[0]
        modes = np.ascontiguousarray(held.modes, dtype=np.int64)
        values = np.ascontiguousarray(held.values, dtype=np.float64)
        winds = np.ascontiguousarray(held.winds, dtype=np.float64)
        ys = np.empty((n, STATE_SIZE))
        qs = np.empty((n, 4))
        qds = np.empty((n, 4))
        accs = np.empty((n, 4))
        jx, jy, jz = self._model.inertia
        start = self._time_ns
        try:
            done, code, t_at, h_at, err, h, y_last, pieces, accepted, rejected, evals, total = run_ticks(
                self._y, np.array(self._q), np.array(self._qd), 0.0 if self._h is None else self._h,
                modes, values, winds, self._limits, self._args(), dt_ns * 1e-9, integ.rtol, integ.atol,
                integ.max_steps_per_tick, p.load.mass, jx, jy, jz, self._energy_bound, ys, qs, qds, accs,
            )
        except ZeroDivisionError:  # compiled code raises it where NumPy would give inf or nan
            msg = f'the integrator divided by zero in the ticks from t = {self._time_ns * 1e-9:.6g} s'
            raise IntegrationError(msg) from None
        if done:
            self._y = ys[done - 1].copy()
            self._q, self._qd = qs[done - 1].tolist(), qds[done - 1].tolist()
            self._h = h
            self._time_ns = start + done * dt_ns
            self._stats = TickStats(pieces, accepted, rejected, evals)
            self._now = (tuple(accs[done - 1].tolist()), tuple(winds[done - 1].tolist()))
        if done < n:
            if code == DIVERGED:
                check_state(y_last, p.load.mass, self._model.inertia, self._energy_bound,
                            (self._time_ns + dt_ns) * 1e-9)
                msg = f'diverged at t = {(self._time_ns + dt_ns) * 1e-9:.9g} s'
                raise IntegrationError(msg)
            check(code, self._time_ns * 1e-9 + t_at, h_at, err, integ.max_steps_per_tick)
            msg = f'integrator status {code} at t = {self._time_ns * 1e-9:.9g} s'
            raise IntegrationError(msg)
        return TickBatch(start, dt_ns, ys, qs, qds, accs, winds, total)

    def advance_many(self, n: int, before_tick: Callable[[int], object] | None = None) -> TickBatch:
        """Advance n ticks in one compiled call: plan_ticks(n, before_tick), then advance_ticks.

        What n calls of advance() give, each after before_tick(k) at its start (to the last bit),
        at a fraction of their cost when the inputs are known ahead (offline, sweeps).

        Raises:
            IntegrationError: As advance_ticks; the inputs are then held as after the last
                before_tick call.
        """
        return self.advance_ticks(self.plan_ticks(n, before_tick))

    def snapshots(self, batch: TickBatch, ticks: np.ndarray | slice | None = None) -> np.ndarray:
        """Return snapshot rows (layout S_*) of a batch's ticks (all by default): what snapshot() shows after each."""
        sel = slice(None) if ticks is None else ticks
        ys = np.ascontiguousarray(batch.states[sel])
        out = np.empty((ys.shape[0], SNAPSHOT_SIZE))
        crane = self._params.crane
        snapshot_rows(
            ys, np.ascontiguousarray(batch.joint_positions[sel]), np.ascontiguousarray(batch.joint_velocities[sel]),
            np.ascontiguousarray(batch.joint_accelerations[sel]), np.ascontiguousarray(batch.winds[sel]),
            self._model.consts, crane.pivot_radius, crane.pivot_height, self._tip_anemometer, self._model.rigid, out,
        )
        return out

    def _tick_compiled(self, modes: Sequence[int], values: Sequence[float], args: np.ndarray) -> tuple:
        integ = self._params.integrator
        y, q, qd, acc, h, pieces, accepted, rejected, evals, code, t_at, h_at, err = compiled_tick(
            self._y, np.array(self._q), np.array(self._qd), np.array(modes, dtype=np.int64), np.array(values),
            self._limits, args,
            integ.dt_ns * 1e-9, 0.0 if self._h is None else self._h, integ.rtol, integ.atol,
            integ.max_steps_per_tick,
        )
        if code:
            check(code, self._time_ns * 1e-9 + t_at, h_at, err, integ.max_steps_per_tick)
        return y, q.tolist(), qd.tolist(), tuple(acc.tolist()), h, pieces, accepted, rejected, evals

    def _tick_python(self, modes: Sequence[int], values: Sequence[float], args: np.ndarray) -> tuple:
        """The tick of compiled_tick, with a Python integrator per piece (a reference)."""
        p = self._params
        integ = p.integrator
        pieces = split_tick(tuple(self._q), tuple(self._qd), self._plans(modes, values), integ.dt_ns * 1e-9)
        y = self._y
        h = self._h
        accepted = rejected = evaluations = 0
        for piece in pieces:
            args[A_Q:A_Q + 4] = piece.position
            args[A_QD:A_QD + 4] = piece.velocity
            args[A_QDD:A_QDD + 4] = piece.acceleration
            if h is not None:
                h = min(h, piece.duration)
            piece_args = args.copy()
            y, stats = self._integrate(
                lambda t, s, a=piece_args: piece_rhs(t, s, a), 0.0, y, piece.duration,  # type: ignore[misc]
                rtol=integ.rtol, atol=integ.atol, first_step=h, max_steps=integ.max_steps_per_tick,
            )
            h = stats.next_step
            accepted += stats.accepted
            rejected += stats.rejected
            evaluations += stats.evaluations
        last = pieces[-1]
        q, qd = [], []
        for j in range(4):
            x, v = advance(last.position[j], last.velocity[j], last.acceleration[j], last.duration)
            if last.acceleration[j] != 0.0 and abs(v) < 1e-12 * p.crane.limits[j].max_velocity:
                v = 0.0
            q.append(x)
            qd.append(v)
        acc = tuple(last.acceleration)
        y = self._model.project(y, self._ends(Piece(0.0, 0.0, tuple(q), tuple(qd), acc), 0.0))
        return y, q, qd, acc, h, len(pieces), accepted, rejected, evaluations

    def snapshot(self) -> Snapshot:
        """Return what the simulation shows now (the inputs as they acted over the last tick)."""
        if self._now is None:  # before the first tick: at rest, with the inputs held now
            ends, wind = self._ends_at_rest(), self._wind_in_force(self.input_status())
        else:
            acc, wind = self._now
            ends = self._ends(Piece(0.0, 0.0, tuple(self._q), tuple(self._qd), acc), 0.0)
        _, forces = self._model.evaluate(self._y, ends, self._model_wind(wind, ends))
        return self._make_snapshot(ends, forces)

    def _make_snapshot(self, ends: RopeEnds, forces: Forces) -> Snapshot:
        y = self._y.tolist()
        quat = (y[6], y[7], y[8], y[9])
        dist = forces.hook_distance
        t = forces.tension
        u = forces.rope_direction
        hook = tuple(ends.tip[i] + dist * u[i] for i in range(3))
        return Snapshot(
            time_ns=self._time_ns,
            position=(y[0], y[1], y[2]),
            orientation=quat,
            velocity=(y[3], y[4], y[5]),
            angular_velocity=(y[10], y[11], y[12]),
            bryant_angles=quat_to_bryant(quat),
            tension=t,
            rope_force=(-t * u[0], -t * u[1], -t * u[2]),
            hook=hook,  # type: ignore[arg-type]
            boom_tip=ends.tip,
            wind=forces.wind_velocity,
            wind_force=forces.wind_force,
            effective_area=forces.effective_area,
            joint_positions=tuple(self._q),  # type: ignore[arg-type]
            joint_velocities=tuple(self._qd),  # type: ignore[arg-type]
            constraint_error=dist - ends.length,
            slack=t < 0.0 if self._params.rope.model == 'rigid' else dist <= ends.length,
        )
