"""Many simulations of one crane advanced together: one compiled call for all of them over some ticks.

A batch holds, per simulation, the load's state, the joints and the integrator's next step, and
takes per call and simulation the velocity commands of some joints (held) and per tick the wind
at the anemometer. It is Simulation.advance() for inputs given at every tick (so none goes stale): the
same compiled tick (kernel.tick), so simulation i of a batch and a Simulation fed
the same inputs agree exactly (docs/exactness.md). Joints not commanded hold, as a Simulation's do before
their first command. It has no moving base (base.py): parameters with a sea state or a tilt are
refused, and it takes no base acceleration.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import DivergenceError, InputError, ParameterError
from .actuator import HOLD, VELOCITY
from .aero import profile_factor
from .base import B_ON, moved, sea_state
from .crane import boom_tip
from .divergence import check_state
from .inputs import ABSURD_WIND, joint_index
from .jit import jit
from .kernel import A_BASE, A_CRANE, A_TIP, A_WIND, WIND, piece_args, state_ok, tick, tip_reading_scale
from .load import C_EXPONENT, C_HOOK_MASS, C_HX, C_HY, C_HZ, C_PROFILE, C_ZA, STATE_SIZE
from .params import JOINT_NAMES, SimParams
from .rotation import quat_to_matrix
from .simulation import Simulation
from .stepper import check
from .swing import rope_angles

OBSERVATION_SIZE = 15
"""Length of observe_into()'s output."""


@jit
def observe_into(y: np.ndarray, q: np.ndarray, qd: np.ndarray, args: np.ndarray, out: np.ndarray) -> None:
    """Write the swing, the joints and the wind at the load of one simulation into out (15).

    out: theta_x, theta_y (rad), their rates (rad/s), the joint positions (4) and velocities (4)
    in JOINT_NAMES order, and the air velocity at the load's height (3, world, m/s). args is a
    piece's argument array with the constants, the crane, the held wind and the tip flag, and its
    base block (A_BASE) the base at the time observed (Simulation.base_block) if it moves: the
    swing is then the rope's from the moved tip, in the world frame. The swing is the rope's, tip
    to hook: with a hook block (hook.mass > 0 in args' constants) y is the state of 19 (hook.py:
    the load's 13, then the hook block's position and velocity) and the rope ends at the hook
    block, as the record's hook does (initial.rope_angles sets the same angles).
    """
    zero = np.zeros(4)
    tip, tip_v, tip_a = boom_tip(q, qd, zero, args[A_CRANE], args[A_CRANE + 1])
    if args[A_BASE + B_ON] != 0.0:  # a moving base carries the tip (args' block at the time observed)
        tip, tip_v, tip_a = moved(args, A_BASE, 0.0, tip, tip_v, tip_a)
    d = np.empty(3)
    dd = np.empty(3)
    if args[C_HOOK_MASS] > 0.0:  # the rope ends at the hook block (hook.py's state of 19)
        for i in range(3):
            d[i] = y[STATE_SIZE + i] - tip[i]
            dd[i] = y[STATE_SIZE + 3 + i] - tip_v[i]
    else:
        r = quat_to_matrix((y[6], y[7], y[8], y[9]))
        h = (args[C_HX], args[C_HY], args[C_HZ])
        w = (y[10], y[11], y[12])
        wh = (w[1] * h[2] - w[2] * h[1], w[2] * h[0] - w[0] * h[2], w[0] * h[1] - w[1] * h[0])
        for i in range(3):
            d[i] = y[i] + r[i][0] * h[0] + r[i][1] * h[1] + r[i][2] * h[2] - tip[i]
            dd[i] = y[3 + i] + r[i][0] * wh[0] + r[i][1] * wh[1] + r[i][2] * wh[2] - tip_v[i]
    tx, ty, tx_d, ty_d, _, _ = rope_angles(
        (d[0], d[1], d[2]), (dd[0], dd[1], dd[2]), (0.0, 0.0, 0.0))
    out[0] = tx
    out[1] = ty
    out[2] = tx_d
    out[3] = ty_d
    for j in range(4):
        out[4 + j] = q[j]
        out[8 + j] = qd[j]
    k = tip_reading_scale(tip[2], args) if args[A_TIP] != 0.0 else 1.0
    kp = profile_factor(y[2], args[C_ZA], args[C_EXPONENT]) if args[C_PROFILE] != 0.0 else 1.0
    for i in range(3):
        out[12 + i] = kp * (k * args[A_WIND + i])


@jit
def observe_batch(ys: np.ndarray, qs: np.ndarray, qds: np.ndarray, args: np.ndarray, out: np.ndarray) -> None:
    """Write observe_into() of every simulation of a batch into the rows of out."""
    for i in range(ys.shape[0]):
        observe_into(ys[i], qs[i], qds[i], args[i], out[i])


DIVERGED = -1
"""Status of a simulation whose state left the finite or passed the energy bound (divergence.py)."""


@jit
def batch_ticks(
    ys: np.ndarray, qs: np.ndarray, qds: np.ndarray, modes: np.ndarray, values: np.ndarray,
    limits: np.ndarray, args: np.ndarray, winds: np.ndarray, dt: float, hs: np.ndarray, rtol: float,
    atol: float, max_steps: int, energy: np.ndarray, active: np.ndarray, status: np.ndarray, where: np.ndarray,
) -> None:
    """Advance every active simulation of a batch by winds.shape[1] ticks, in place, in one call.

    Each tick k sets simulation i's wind to winds[i, k] (in args[i]) and runs kernel.tick (see
    it for the other arguments), then the divergence guard of Simulation.advance: a non-finite
    state or a kinetic energy above energy = (mass, Jx, Jy, Jz, bound). status[i] is 0 when all
    went well; else the stepper's code or DIVERGED, where[i] = (tick, time into it, step, error
    ratio), and ys[i] the state that failed the guard (DIVERGED) or the last good one.
    """
    mass, jx, jy, jz, bound = energy[0], energy[1], energy[2], energy[3], energy[4]
    for i in range(ys.shape[0]):
        status[i] = 0
        if not active[i]:
            continue
        for k in range(winds.shape[1]):
            for c in range(3):
                args[i, A_WIND + c] = winds[i, k, c]
            y, x, v, _, h, _, _, _, _, code, t_at, h_at, err = tick(
                ys[i], qs[i], qds[i], modes[i], values[i], limits, args[i], dt, hs[i], rtol, atol, max_steps)
            if code != 0:
                status[i] = code
                where[i, 0] = k
                where[i, 1] = t_at
                where[i, 2] = h_at
                where[i, 3] = err
                break
            ys[i] = y
            if not state_ok(y, mass, jx, jy, jz, bound):
                status[i] = DIVERGED
                where[i, 0] = k
                break
            qs[i] = x
            qds[i] = v
            hs[i] = h


class Batch:
    """n simulations of one set of parameters, each fed velocity commands and wind at every tick."""

    def __init__(self, params: SimParams, n: int, *, joints: Sequence[int | str] = JOINT_NAMES) -> None:
        """Build n simulations at the initial state of params; joints are the ones commanded.

        Raises:
            InputError: n < 1 or an unknown joint.
            ParameterError: The parameters move the base (a sea state or a tilt, base.*): not supported.
            ParameterError: A hook block (hook.mass > 0): a batch carries the state without one.
        """
        if n < 1:
            msg = f'a batch needs at least one simulation, got {n}'
            raise InputError(msg)
        if sea_state(params)[B_ON] != 0.0:
            msg = ('a batch of simulations does not support a moving base: the sea state and tilt (base.*) '
                   'must be 0 (core.Simulation and CraneWindEnv take them)')
            raise ParameterError(msg)
        if params.hook.enabled:
            msg = (f'a batch runs without a hook block, got hook.mass = {params.hook.mass!r} kg '
                   '(core.Simulation and CraneWindEnv take one)')
            raise ParameterError(msg)
        self.params = params
        self.joints = tuple(joint_index(j) for j in joints)
        self._template = Simulation(params)
        self._limits = np.array(
            [(lim.min, lim.max, lim.max_velocity, lim.max_acceleration) for lim in params.crane.limits])
        self._vmax = self._limits[list(self.joints), 2] if self.joints else np.zeros(0)
        self._model = self._template.model
        self._energy_bound = self._template.energy_bound
        self.n = n
        self.y = np.zeros((n, STATE_SIZE))
        self.q = np.zeros((n, 4))
        self.qd = np.zeros((n, 4))
        self.h = np.zeros(n)
        self.time_ns = np.zeros(n, dtype=np.int64)
        self.args = np.tile(piece_args(params, self._model.consts), (n, 1))
        self.modes = np.full((n, 4), HOLD, dtype=np.int64)
        self.values = np.zeros((n, 4))
        self._status = np.zeros(n, dtype=np.int64)
        self._where = np.zeros((n, 4))
        self._energy = np.array((params.load.mass, *self._model.inertia, self._energy_bound))
        self.reset(np.ones(n, dtype=bool))

    def reset(self, mask: np.ndarray) -> None:
        """Return the simulations where mask is true to the initial state at time 0, holding."""
        start = self._template
        start.reset()
        positions, velocities = start.joints
        self.y[mask] = start.state
        self.q[mask] = positions
        self.qd[mask] = velocities
        self.h[mask] = 0.0
        self.time_ns[mask] = 0
        self.modes[mask] = HOLD
        self.values[mask] = 0.0
        self.args[mask, WIND] = 0.0

    def advance(self, commands: np.ndarray, wind: np.ndarray, *, only: np.ndarray | None = None) -> None:
        """Advance every simulation one tick with these velocity commands (n, joints) and winds (n, 3).

        As advance_ticks() with one tick.
        """
        self.advance_ticks(commands, np.asarray(wind, dtype=float).reshape(self.n, 1, 3), only=only)

    def advance_ticks(self, commands: np.ndarray, winds: np.ndarray, *, only: np.ndarray | None = None) -> None:
        """Advance every simulation winds.shape[1] ticks: winds (n, ticks, 3), velocity commands (n, joints) held.

        One compiled call (batch_ticks) for all. Commands are clamped to the speed limits, as
        Simulation.command_velocity does. With only (n booleans), the simulations where it is
        false neither take the inputs nor advance.

        Raises:
            InputError: Non-finite inputs or an absurd wind.
            IntegrationError: The integrator failed in a simulation (DivergenceError: it diverged);
                the message names which and when; none of the batch advanced.
        """
        active = np.ones(self.n, dtype=bool) if only is None else np.asarray(only, dtype=bool).reshape(self.n)
        commands = np.asarray(commands, dtype=float).reshape(self.n, len(self.joints))
        winds = np.ascontiguousarray(winds, dtype=float).reshape(self.n, -1, 3)
        if not (np.all(np.isfinite(commands[active])) and np.all(np.isfinite(winds[active]))):
            msg = 'batch inputs are not finite'
            raise InputError(msg)
        speed = np.sqrt(np.max(np.sum(winds[active] ** 2, axis=2), initial=0.0))
        if speed > ABSURD_WIND:
            msg = f'wind speed {speed:.6g} m/s is absurd (limit {ABSURD_WIND:g} m/s)'
            raise InputError(msg)
        for k, j in enumerate(self.joints):
            self.values[active, j] = np.minimum(self._vmax[k], np.maximum(-self._vmax[k], commands[active, k]))
            self.modes[active, j] = VELOCITY
        integ = self.params.integrator
        dt_ns = integ.dt_ns
        before = (self.y.copy(), self.q.copy(), self.qd.copy(), self.h.copy(), self.args.copy())
        batch_ticks(self.y, self.q, self.qd, self.modes, self.values, self._limits, self.args, winds,
                    dt_ns * 1e-9, self.h, integ.rtol, integ.atol, integ.max_steps_per_tick, self._energy,
                    active, self._status, self._where)
        failed = np.flatnonzero(self._status != 0).tolist()
        if failed:
            i = failed[0]
            tick, t_at, h_at, err = self._where[i].tolist()
            t_s = (self.time_ns[i] + round(tick) * dt_ns) * 1e-9
            try:
                if self._status[i] == DIVERGED:
                    check_state(self.y[i], self.params.load.mass, self._model.inertia, float(self._energy[4]),
                                t_s + dt_ns * 1e-9)
                    msg = f'energy blow-up at t = {t_s + dt_ns * 1e-9:.9g} s'  # exactly at the bound
                    raise DivergenceError(msg)
                check(int(self._status[i]), t_s + t_at, h_at, err, integ.max_steps_per_tick)
            except Exception as exc:  # noqa: BLE001 - any fault of one sim: its state is put back, then raised
                self.y, self.q, self.qd, self.h, self.args = before
                msg = f'simulation {i} of the batch: {exc}'
                raise type(exc)(msg) from None
        self.time_ns[active] += winds.shape[1] * dt_ns

    def observe(self) -> np.ndarray:
        """Return the observations (n, OBSERVATION_SIZE) of observe_into()."""
        out = np.empty((self.n, OBSERVATION_SIZE))
        observe_batch(self.y, self.q, self.qd, self.args, out)
        return out
