"""Many simulations of one crane advanced together: one compiled call per tick for all of them.

A batch holds, per simulation, the load's state, the joints and the integrator's next step, and
takes per tick and simulation the velocity commands of some joints and the wind at the
anemometer. It is Simulation.advance() for inputs given at every tick (so none goes stale): the
same compiled tick (simulation.compiled_tick), so simulation i of a batch and a Simulation fed
the same inputs agree to the last bit. Joints not commanded hold, as a Simulation's do before
their first command.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .actuator import HOLD, VELOCITY
from .aero import profile_factor
from .crane import boom_tip
from .divergence import check_state
from .errors import InputError
from .jit import jit
from .load import C_EXPONENT, C_HX, C_HY, C_HZ, C_PROFILE, C_ZA, STATE_SIZE
from .params import JOINT_NAMES, SimParams
from .rotation import quat_to_matrix
from .simulation import (
    ABSURD_WIND,
    A_CRANE,
    A_TIP,
    A_WIND,
    Simulation,
    compiled_tick,
    joint_index,
    piece_args,
    tip_reading_scale,
)
from .stepper import check
from .swing import rope_angles

OBSERVATION_SIZE = 15
"""Length of observe_into()'s output."""


@jit
def observe_into(y: np.ndarray, q: np.ndarray, qd: np.ndarray, args: np.ndarray, out: np.ndarray) -> None:
    """Write the swing, the joints and the wind at the load of one simulation into out (15).

    out: theta_x, theta_y (rad), their rates (rad/s), the joint positions (4) and velocities (4)
    in JOINT_NAMES order, and the air velocity at the load's height (3, world, m/s). args is a
    piece's argument array with the constants, the crane, the held wind and the tip flag.
    """
    zero = np.zeros(4)
    tip, tip_v, _ = boom_tip(q, qd, zero, args[A_CRANE], args[A_CRANE + 1])
    r = quat_to_matrix((y[6], y[7], y[8], y[9]))
    h = (args[C_HX], args[C_HY], args[C_HZ])
    w = (y[10], y[11], y[12])
    wh = (w[1] * h[2] - w[2] * h[1], w[2] * h[0] - w[0] * h[2], w[0] * h[1] - w[1] * h[0])
    d = np.empty(3)
    dd = np.empty(3)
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


@jit
def batch_tick(
    ys: np.ndarray, qs: np.ndarray, qds: np.ndarray, modes: np.ndarray, values: np.ndarray,
    limits: np.ndarray, args: np.ndarray, dt: float, hs: np.ndarray, rtol: float, atol: float,
    max_steps: int, active: np.ndarray, status: np.ndarray, where: np.ndarray,
) -> None:
    """Advance every simulation of a batch by one tick, in place (see compiled_tick for the arguments).

    status[i] is the stepper's code of simulation i (0: ok, its state advanced; else left as it
    was, and where[i] holds the failure's time into the tick, step and error ratio). Simulations
    whose active[i] is false are left alone (status 0).
    """
    for i in range(ys.shape[0]):
        status[i] = 0
        if not active[i]:
            continue
        y, x, v, _, h, _, _, _, _, code, t_at, h_at, err = compiled_tick(
            ys[i], qs[i], qds[i], modes[i], values[i], limits, args[i], dt, hs[i], rtol, atol, max_steps)
        status[i] = code
        if code != 0:
            where[i, 0] = t_at
            where[i, 1] = h_at
            where[i, 2] = err
            continue
        ys[i] = y
        qs[i] = x
        qds[i] = v
        hs[i] = h


class Batch:
    """n simulations of one set of parameters, each fed velocity commands and wind at every tick."""

    def __init__(self, params: SimParams, n: int, *, joints: Sequence[int | str] = JOINT_NAMES) -> None:
        """Build n simulations at the initial state of params; joints are the ones commanded.

        Raises:
            InputError: n < 1 or an unknown joint.
        """
        if n < 1:
            msg = f'a batch needs at least one simulation, got {n}'
            raise InputError(msg)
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
        self._where = np.zeros((n, 3))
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
        self.args[mask, A_WIND:A_WIND + 3] = 0.0

    def advance(self, commands: np.ndarray, wind: np.ndarray, *, only: np.ndarray | None = None) -> None:
        """Advance every simulation one tick with these velocity commands (n, joints) and winds (n, 3).

        Commands are clamped to the speed limits, as Simulation.command_velocity does. With only
        (n booleans), the simulations where it is false neither take the inputs nor advance.

        Raises:
            InputError: Non-finite inputs or an absurd wind.
            IntegrationError: The integrator failed in a simulation (DivergenceError: it diverged);
                the message names which; none of the batch advanced.
        """
        active = np.ones(self.n, dtype=bool) if only is None else np.asarray(only, dtype=bool).reshape(self.n)
        commands = np.asarray(commands, dtype=float).reshape(self.n, len(self.joints))[active]
        wind = np.asarray(wind, dtype=float).reshape(self.n, 3)[active]
        if not (np.all(np.isfinite(commands)) and np.all(np.isfinite(wind))):
            msg = 'batch inputs are not finite'
            raise InputError(msg)
        speed = np.sqrt(np.sum(wind * wind, axis=1))
        if np.any(speed > ABSURD_WIND):
            msg = f'wind speed {speed.max():.6g} m/s is absurd (limit {ABSURD_WIND:g} m/s)'
            raise InputError(msg)
        for k, j in enumerate(self.joints):
            self.values[active, j] = np.minimum(self._vmax[k], np.maximum(-self._vmax[k], commands[:, k]))
            self.modes[active, j] = VELOCITY
        self.args[active, A_WIND:A_WIND + 3] = wind
        integ = self.params.integrator
        before = (self.y.copy(), self.q.copy(), self.qd.copy(), self.h.copy())
        batch_tick(self.y, self.q, self.qd, self.modes, self.values, self._limits, self.args,
                   integ.dt_ns * 1e-9, self.h, integ.rtol, integ.atol, integ.max_steps_per_tick,
                   active, self._status, self._where)
        # The divergence guard of Simulation.advance, for all at once; check_state words a failure.
        y = self.y
        jx, jy, jz = self._model.inertia
        energy = 0.5 * (self.params.load.mass * np.sum(y[:, 3:6] ** 2, axis=1)
                        + jx * y[:, 10] ** 2 + jy * y[:, 11] ** 2 + jz * y[:, 12] ** 2)
        bad = active & ((self._status != 0) | ~np.isfinite(energy) | (energy > self._energy_bound))
        try:
            for i in np.flatnonzero(bad).tolist():
                t_s = self.time_ns[i] * 1e-9
                if self._status[i]:
                    where = self._where[i]
                    check(int(self._status[i]), t_s + where[0], where[1], where[2], integ.max_steps_per_tick)
                check_state(self.y[i], self.params.load.mass, self._model.inertia, self._energy_bound,
                            t_s + integ.dt_ns * 1e-9)
        except Exception as exc:
            self.y, self.q, self.qd, self.h = before
            msg = f'simulation {i} of the batch: {exc}'
            raise type(exc)(msg) from None
        self.time_ns[active] += integ.dt_ns

    def observe(self) -> np.ndarray:
        """Return the observations (n, OBSERVATION_SIZE) of observe_into()."""
        out = np.empty((self.n, OBSERVATION_SIZE))
        observe_batch(self.y, self.q, self.qd, self.args, out)
        return out
