"""The simulation: the held inputs (inputs.py), the kernel's ticks (kernel.py) and what they show (snapshot.py).

Time is kept in integer nanoseconds of sim time, so that tick n is at exactly n * dt_ns. One entry
point advances: advance(n, before_tick) runs n ticks in one call of the kernel, in machine code
when numba is there, as Python otherwise (the same function); step() is advance() and snapshot().
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..errors import InputError, IntegrationError, ParameterError
from .actuator import POSITION, VELOCITY
from .aero import profile_factor
from .base import B_ON, B_P, B_T, BASE_SIZE, moved, sea_state
from .crane import boom_tip
from .divergence import check_state, kinetic_energy_bound
from .hook import HOOKED_STATE_SIZE, hook_project, hooked_state
from .inputs import ABSURD_WIND, Applied, HeldInputs, Inputs, InputStatus, check_finite, joint_index
from .kernel import (
    DIVERGED,
    MIN_TIP_HEIGHT,
    O_DONE,
    OUT_SIZE,
    R_BASE,
    R_BASE_TIME,
    U_BASE,
    Outcome,
    fill,
    fill_rows,
    piece_args,
    run,
    setup,
)
from .load import STATE_SIZE, LoadModel, RopeEnds
from .params import JOINT_NAMES, SimParams
from .reference import run as reference_run
from .rotation import bryant_to_quat, quat_to_matrix
from .snapshot import TICK_FLOATS, Snapshot, empty_records, records
from .stepper import Integrator, check, integrate

Vec3 = tuple[float, float, float]


_FILL_ONE = np.ones(1, dtype=np.bool_)
_FILL_ONE.flags.writeable = False


class TickStats(NamedTuple):
    """What the integrator did in the last tick."""

    pieces: int
    accepted: int
    rejected: int
    evaluations: int


class Ticks(NamedTuple):
    """What Simulation.advance did: a TICK record per tick (snapshot.py), as float rows."""

    start_ns: int
    """Sim time before the first tick, ns; tick k ends at start_ns + (k + 1) * dt_ns."""
    dt_ns: int
    rows: np.ndarray
    """(n, TICK_FLOATS): the records; records() names their fields."""
    evaluations: int
    """Right-hand-side evaluations in all."""
    first_not_finite: int
    """The first tick whose filled record holds a number that is not finite, or -1."""

    def times_ns(self) -> np.ndarray:
        """Return the sim time after each tick, ns (int64)."""
        return self.start_ns + self.dt_ns * np.arange(1, self.rows.shape[0] + 1, dtype=np.int64)

    def records(self) -> np.ndarray:
        """Return the rows as records of dtype TICK (a view): records()['tension'] and so on."""
        return records(self.rows)

    def snapshot(self, k: int) -> Snapshot:
        """Return the Snapshot after tick k (filled when advanced)."""
        return Snapshot.of(self.start_ns + (k + 1) * self.dt_ns, self.rows[k])


class Simulation:
    """The crane, the rope and the load, advanced one fixed tick at a time."""

    def __init__(self, params: SimParams, *, integrator: Integrator = integrate) -> None:
        """Build the simulation at its initial state.

        Args:
            params: The parameters.
            integrator: What integrates each piece of a tick; stepper.integrate (DOPRI5, the
                compiled kernel) unless a reference integrator is wanted (reference.py).
        """
        if integrator is not integrate and params.hook.enabled:
            msg = f'the reference integrators run without a hook block, got hook.mass = {params.hook.mass!r} kg'
            raise ParameterError(msg)
        self._integrate = integrator
        self._rec = empty_records(1)[0]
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
        return records(self._rec)['state'].copy()

    @property
    def hook_state(self) -> np.ndarray:
        """Return a copy of the hook block's position and velocity (6, world; hook.py), zeros without one."""
        return records(self._rec)['hook_state'].copy()

    def base_block(self) -> np.ndarray:
        """Return the base now as a base block (base.py's layout B_*): moved(block, 0, 0.0, ...) carries a point.

        The parameters' sea state and tilt, the driven translation and the acceleration of the last
        tick, the sim time; B_ON set if the base moves (as fill() reads a record).
        """
        b = self._setup[U_BASE:U_BASE + BASE_SIZE].copy()
        rec = self._rec
        b[B_P:B_P + 9] = rec[R_BASE:R_BASE + 9]
        b[B_T] = rec[R_BASE_TIME]
        b[B_ON] = float(b[B_ON] != 0.0 or bool(np.any(b[B_P:B_P + 9] != 0.0)))
        return b

    @property
    def last_tick(self) -> TickStats:
        """Return the integrator's statistics of the last tick."""
        return self._stats

    @property
    def joints(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Return the joint positions and velocities now, JOINT_NAMES order (rad, m, rad/s, m/s)."""
        rec = records(self._rec)
        return tuple(rec['joint_positions'].tolist()), tuple(rec['joint_velocities'].tolist())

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
        self._energy_bound = kinetic_energy_bound(params, max_wind=ABSURD_WIND, min_tip_height=MIN_TIP_HEIGHT)
        self._limits = np.array(
            [(lim.min, lim.max, lim.max_velocity, lim.max_acceleration) for lim in params.crane.limits]
        )
        self._setup = setup(params, self._model, self._energy_bound)
        self._dt_ns = params.integrator.dt_ns
        self._args = piece_args(params, self._model.consts)
        self._out = np.zeros(OUT_SIZE)
        self._failed = np.empty(HOOKED_STATE_SIZE)
        self._base_row = np.zeros((1, 4))
        self._one: tuple[Applied, np.ndarray, np.ndarray, np.ndarray] | None = None
        """The arrays of one tick's applied inputs, kept while the same Applied comes again."""
        self._applied_cache: tuple[int, int, int | None, Applied] | None = None
        """(inputs set, sim time, time to look again or None, applied()) of the last applied()."""
        self._filled = False
        if hasattr(self, '_inputs'):
            self._inputs.params = params

    def reset(self) -> None:
        """Return to the initial state at time 0, with no inputs held."""
        p = self._params
        self._time_ns = 0
        self._inputs = Inputs(p)
        self._applied_cache = None
        self._stats = TickStats(0, 0, 0, 0)
        self._ticked = False
        self._filled = False
        q = (p.crane.initial_slew, p.crane.initial_telescope, p.crane.initial_luff, p.rope.length)
        tip, vel, acc = boom_tip(q, (0.0,) * 4, (0.0,) * 4, p.crane.pivot_radius, p.crane.pivot_height)
        ends = RopeEnds(tip, vel, acc, q[3], 0.0, 0.0)
        tx, ty = p.initial.rope_angles
        # The rope turned from straight down by tx about world x, then by ty about world y.
        rope = (-math.sin(ty) * math.cos(tx), math.sin(tx), -math.cos(ty) * math.cos(tx))
        base = sea_state(p)
        if base[B_ON] != 0.0:  # the crane on its moving base: the rope hangs as given from the moved tip
            tip, vel, acc = moved(base, 0, 0.0, tip, vel, acc)
            ends = RopeEnds(tip, vel, acc, q[3], 0.0, 0.0)
        hook = tuple(ends.tip[i] + ends.length * rope[i] for i in range(3))
        quat = bryant_to_quat(*p.initial.bryant_angles)
        r = quat_to_matrix(quat)
        h = p.load.hook_offset
        rh = [sum(r[i][k] * h[k] for k in range(3)) for i in range(3)]  # type: ignore[index,misc]
        y = np.zeros(STATE_SIZE)
        y[0:3] = [hook[i] - rh[i] for i in range(3)]
        y[6:10] = quat
        y[10:13] = p.initial.angular_velocity
        if base[B_ON] != 0.0:  # at rest relative to the base: its velocity at the centre of mass
            y[3:6] = _base_velocity_at(base, y[0:3].tolist())
        self._rec = empty_records(1)[0]
        rec = records(self._rec)
        if p.hook.enabled:  # the hook where the rope ends, the sling on along the rope (hook.py)
            full = hooked_state(y, hook, rope, p.hook.sling_length, h)  # type: ignore[arg-type]
            full = hook_project(full, self._model.consts, ends.as_array())
            rec['state'] = full[:STATE_SIZE]
            rec['hook_state'] = full[STATE_SIZE:]
        else:
            rec['state'] = self._model.project(y, ends)
            rec['hook_state'] = 0.0
        rec['joint_positions'] = q
        rec['joint_velocities'] = rec['joint_accelerations'] = rec['step'] = rec['applied_wind'] = 0.0
        rec['base_position'] = rec['base_velocity'] = rec['base_acceleration'] = rec['base_time'] = 0.0

    # Inputs ------------------------------------------------------------------------------

    def set_wind(self, velocity: Vec3) -> None:
        """Hold a wind vector measured at the anemometer, world frame, m/s (where the air goes).

        Raises:
            InputError: A component is not finite or the speed is absurd.
        """
        self._inputs.set_wind(velocity, self._time_ns)

    def set_wind_speed(self, speed: float) -> None:
        """Hold a wind speed, m/s, blowing towards the parameter wind.direction.

        Raises:
            InputError: The speed is negative, not finite or absurd.
        """
        speed = float(speed)
        check_finite('wind speed', (speed,))
        if speed < 0.0:
            msg = f'wind speed must not be negative, got {speed!r} m/s'
            raise InputError(msg)
        direction = self._params.inputs.wind_direction
        self.set_wind((speed * math.cos(direction), speed * math.sin(direction), 0.0))

    def set_base_acceleration(self, acceleration: Vec3) -> None:
        """Hold the crane base's acceleration, world frame, m/s^2, from the next tick on (base.py).

        The base's driven translation follows it exactly (constant over each tick); (0, 0, 0) holds
        the base's velocity. Held until the next one, with no timeout.

        Raises:
            InputError: A component is not finite or the magnitude is absurd.
        """
        self._inputs.set_base_acceleration(acceleration)

    def command_velocity(self, joint: int | str, velocity: float) -> float:
        """Command a joint's velocity; return the command after clamping to the speed limit.

        Raises:
            InputError: Unknown joint or a non-finite value.
        """
        return self._inputs.command(joint_index(joint), VELOCITY, velocity, self._time_ns)

    def command_position(self, joint: int | str, position: float) -> float:
        """Set a joint's target position; return it after clamping to the position limits.

        Raises:
            InputError: Unknown joint or a non-finite value.
        """
        return self._inputs.command(joint_index(joint), POSITION, position, self._time_ns)

    def input_status(self) -> InputStatus:
        """Return the ages and states of the held inputs."""
        return self._inputs.status(self._time_ns)

    def applied(self) -> Applied:
        """Return what the next tick feeds the physics from the held inputs (see Applied).

        The same object again while nothing can have changed it: no input set since, and no
        held input come of age to go stale.
        """
        cache = self._applied_cache
        now = self._time_ns
        count = self._inputs.count
        if cache is not None and cache[0] == count and cache[1] <= now and (cache[2] is None or now < cache[2]):
            return cache[3]
        held = self._inputs.held(now)
        applied = Inputs.applied_of(held)
        self._applied_cache = (count, now, held.recheck, applied)
        return applied

    def boom_tip_wind(self) -> Vec3:
        """Return the wind in force at the boom tip's height now, world frame, m/s.

        The held wind (after the stale policy) if the anemometer is on the tip or there is no
        profile; with a fixed anemometer, the power law from its height to the tip's.
        """
        wind = self.applied().wind
        aero = self._params.aero
        if aero.profile != 'power_law' or aero.anemometer_mount == 'boom_tip':
            return wind
        crane = self._params.crane
        q, qd = self.joints
        tip = boom_tip(q, qd, (0.0,) * 4, crane.pivot_radius, crane.pivot_height)[0]
        k = profile_factor(tip[2], aero.anemometer_height, aero.profile_exponent)
        return (k * wind[0], k * wind[1], k * wind[2])

    def plan(self, n: int, before_tick: Callable[[int], object] | None = None) -> HeldInputs:
        """Return the inputs in force over the next n ticks, applying tick k's inputs first.

        before_tick(k) is called with the sim time at tick k's start (time_ns reads it), to apply
        what arrives by then (set_wind, command_velocity, ...); then the held inputs, their ages
        and staleness give tick k's row. If before_tick(k) returns False, the plan ends before
        tick k (k rows). Afterwards the time is back where it was, the inputs held as after the
        last call: advance(held=plan) runs the ticks.
        """
        dt_ns = self._dt_ns
        start = self._time_ns
        modes = np.empty((n, len(JOINT_NAMES)), dtype=np.int64)
        values = np.empty((n, len(JOINT_NAMES)))
        winds = np.empty((n, 3))
        bases = np.empty((n, 3))
        seen = -1
        recheck: int | None = None
        first = 0
        row: tuple[np.ndarray, np.ndarray, Vec3, Vec3] | None = None
        try:
            for k in range(n):
                t = start + k * dt_ns
                self._time_ns = t
                if before_tick is not None and before_tick(k) is False:
                    n = k
                    break
                if row is None or seen != self._inputs.count or (recheck is not None and t >= recheck):
                    if row is not None:
                        modes[first:k], values[first:k], winds[first:k], bases[first:k] = row
                    held = self._inputs.held(t)
                    recheck = held.recheck
                    row = (np.array(held.modes), np.array(held.values), held.wind, held.base)
                    seen = self._inputs.count
                    first = k
            if row is not None:
                modes[first:n], values[first:n], winds[first:n], bases[first:n] = row
        finally:
            self._time_ns = start
        return HeldInputs(modes[:n], values[:n], winds[:n], bases[:n])

    # Stepping ----------------------------------------------------------------------------

    def step(self, applied: Applied | None = None) -> Snapshot:
        """Advance one tick of 1/rate_hz; return the new snapshot (see advance())."""
        self.advance(applied=applied)
        return self.snapshot()

    def advance(
        self, n: int = 1, before_tick: Callable[[int], object] | None = None, *, applied: Applied | None = None,
        held: HeldInputs | None = None, snapshots: bool | np.ndarray = True,
    ) -> Ticks:
        """Advance n ticks of 1/rate_hz in one call of the kernel; return their records.

        Args:
            n: Ticks.
            before_tick: Called at each tick's start to apply what arrives by then (see plan()).
            applied: What every tick feeds the physics instead of the held inputs (a replay of a
                run's applied inputs, checked with check_applied).
            held: The inputs in force over each tick (plan()'s); n is then len(held.winds).
            snapshots: Whether to fill what follows from each tick's state (bool, or per tick);
                unfilled fields of a record are NaN.

        Raises:
            IntegrationError: The integrator failed, or a DivergenceError; the simulation then
                stands at the start of the failing tick, with the ticks before it done.
        """
        bases: np.ndarray | None
        if applied is not None:
            modes, values, winds = self._applied_arrays(applied, n)
            bases = None if not any(applied.base) else np.repeat(np.array([applied.base]), n, axis=0)
        elif n == 1 and before_tick is None and held is None:
            now = self._inputs.held(self._time_ns)
            modes = np.array([now.modes], dtype=np.int64)
            values, winds = np.array([now.values]), np.array([now.wind])
            bases = None if not any(now.base) else np.array([now.base])
        else:
            modes, values, winds, bases = self.plan(n, before_tick) if held is None else held
            n = winds.shape[0]
            modes = np.ascontiguousarray(modes, dtype=np.int64)
            values = np.ascontiguousarray(values, dtype=np.float64)
            winds = np.ascontiguousarray(winds, dtype=np.float64)
        if isinstance(snapshots, np.ndarray):
            fills = np.ascontiguousarray(snapshots, dtype=np.bool_)
            full = bool(fills.all())
        else:
            full = bool(snapshots)
            fills = _FILL_ONE if n == 1 and full else np.full(n, full)
        return self._run(modes, values, winds, fills, full, bases)

    def fill(self, ticks: Ticks, which: np.ndarray | None = None) -> np.ndarray:
        """Fill what follows from the state of the given ticks' records (all by default); return those rows.

        For ticks advanced with snapshots=False: the numbers advance(snapshots=True) gives.
        """
        picked = np.arange(ticks.rows.shape[0]) if which is None else np.asarray(which, dtype=np.int64)
        fill_rows(ticks.rows, picked, self._model.consts, self._setup)
        return ticks.rows[picked]

    def snapshot(self) -> Snapshot:
        """Return what the simulation shows now (the inputs as they acted over the last tick)."""
        return Snapshot.of(self._time_ns, self.snapshot_row())

    def snapshot_row(self) -> np.ndarray:
        """Return the record now as a float row (TICK_FLOATS,), filled (snapshot.py names its fields)."""
        if not self._ticked:  # before the first tick: at rest, with the inputs held now
            records(self._rec)['applied_wind'] = self._inputs.held(self._time_ns).wind
            self._filled = False
        if not self._filled:
            fill(self._rec, self._model.consts, self._setup)
            self._filled = True
        return self._rec

    def _applied_arrays(self, applied: Applied, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        one = self._one
        if one is None or one[0] is not applied:
            modes, values = applied.arrays()
            one = self._one = (applied, np.array([modes], dtype=np.int64), np.array([values]),
                               np.array([applied.wind], dtype=np.float64))
        if n == 1:
            return one[1], one[2], one[3]
        return np.repeat(one[1], n, axis=0), np.repeat(one[2], n, axis=0), np.repeat(one[3], n, axis=0)

    def _bases(self, bases: np.ndarray | None, n: int) -> np.ndarray:
        """Return the kernel's (n, 4) base rows: the base acceleration of each tick and its end time, s."""
        dt_ns = self._dt_ns
        if n == 1:  # the live tick: one row kept, no arrays made
            row = self._base_row
            if bases is None:
                row[0, 0] = row[0, 1] = row[0, 2] = 0.0
            else:
                row[0, :3] = bases[0]
            row[0, 3] = (self._time_ns + dt_ns) * 1e-9
            return row
        rows = np.zeros((n, 4))
        if bases is not None:
            rows[:, :3] = bases
        rows[:, 3] = (self._time_ns + dt_ns * np.arange(1, n + 1, dtype=np.int64)) * 1e-9
        return rows

    def _run(self, modes: np.ndarray, values: np.ndarray, winds: np.ndarray, fills: np.ndarray, full: bool,
             bases: np.ndarray | None = None) -> Ticks:
        n = winds.shape[0]
        base_rows = self._bases(bases, n)
        rows = np.empty((n, TICK_FLOATS)) if full else empty_records(n)  # a full fill writes every field
        out = self._out
        out[O_DONE] = 0.0
        start = self._time_ns
        try:
            if self._integrate is integrate:
                status = run(self._rec, modes, values, winds, fills, self._limits, self._args, self._model.consts,
                             self._setup, out, rows, self._failed, base_rows)
            else:
                status = reference_run(self._integrate, self._params, self._model, self._rec, modes, values, winds,
                                       fills, self._args, self._setup, out, rows, self._failed, base_rows)
        except ZeroDivisionError:  # compiled code raises it where NumPy would give inf or nan
            where = 'tick at' if n == 1 else 'ticks from'
            msg = f'the integrator divided by zero in the {where} t = {start * 1e-9:.6g} s'
            raise IntegrationError(msg) from None
        o = Outcome.of(out)
        dt_ns = self._dt_ns
        if o.done:
            self._filled = bool(fills[o.done - 1])
            # The last record is shared while filled; a copy otherwise, so that snapshot() fills its own.
            self._rec = rows[o.done - 1] if self._filled else rows[o.done - 1].copy()
            self._time_ns = start + o.done * dt_ns
            self._stats = TickStats(o.pieces, o.accepted, o.rejected, o.evaluations)
            self._ticked = True
        if status != 0:
            time_s = self._time_ns * 1e-9
            if status == DIVERGED:
                check_state(self._failed[:STATE_SIZE], self._params.load.mass, self._model.inertia,
                            self._energy_bound, (self._time_ns + dt_ns) * 1e-9)
            else:
                check(status, time_s + o.t, o.h, o.error_ratio, self._params.integrator.max_steps_per_tick)
            msg = f'tick status {status} at t = {time_s:.9g} s'  # what check and check_state raise for
            raise IntegrationError(msg)
        return Ticks(start, dt_ns, rows, o.total, o.first_not_finite)


def _base_velocity_at(base: np.ndarray, point: list[float]) -> Vec3:
    """Return the velocity of the moving base (a base block at t) at a world point (base.py)."""
    # The point in the base frame: R^T (x - P), with R and P of moved() at the block's time.
    origin = moved(base, 0, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[0]
    ex = moved(base, 0, 0.0, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[0]
    ey = moved(base, 0, 0.0, (0.0, 1.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[0]
    ez = moved(base, 0, 0.0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[0]
    rel = [point[i] - origin[i] for i in range(3)]
    local = tuple(sum((e[i] - origin[i]) * rel[i] for i in range(3)) for e in (ex, ey, ez))
    return moved(base, 0, 0.0, local, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[1]  # type: ignore[arg-type]
