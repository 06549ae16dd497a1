"""The load's linear model about a hanging equilibrium: (A, B, C, D) for python-control and the like.

The model is the core's own right-hand side (kernel.piece_rhs, the function the integrator
steps), written in minimal coordinates of the rigid rope and differentiated numerically by central
differences. States (in this order):

    theta_x, theta_y          rope angles from the vertical, rad (as initial.rope_angles)
    rot_x, rot_y, rot_z       the load's rotation from its equilibrium orientation, body frame,
                              rad (rotation vector: R = R_eq Exp(rot))
    theta_x_rate, theta_y_rate, omega_x, omega_y, omega_z   their rates (omega: body, rad/s)
    <joint>, <joint>_rate     position and velocity of each chosen joint (rad, m; /s)

Inputs: the chosen joints' accelerations (rad/s^2, m/s^2), then the wind at the anemometer
wind_x, wind_y, wind_z (world, m/s). Outputs: the load's centre of mass x, y, z (world, m), the
rope angles and the chosen joints' positions. D is zero. All are deviations from the operating
point (x0, u0, y0 of the model).

With a hook block (hook.mass > 0, core/hook.py) the swing states are HOOK_SWING_STATES: the rope's
angles theta_x, theta_y (tip to hook), the sling's sling_x, sling_y (hook to the load's hook point, the
same convention), the load's rotation, and their rates; inputs and outputs as above.

The crane stands on a level base that is still: a sea state or a tilt (base.*, core/base.py) is
refused (a moving base has no hanging equilibrium). The outrigger reactions (stability.*,
core/stability.py) follow from the motion without acting on it: stability.enabled leaves the
model as it is.

The rigid rope's constraint is exact in these coordinates (the hook stays on the sphere of radius
chi about the tip), so the model has no constraint-drift modes. A joint that is not chosen stays at
its operating-point position. The drag's projected area has a kink where a box face lies along
the wind (eq. 15, |e . w|); there the central difference gives the mean of the two sides.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.optimize import root

from ..core.crane import boom_tip
from ..core.inputs import joint_index
from ..core.kernel import JOINTS, WIND, piece_args, piece_rhs
from ..core.load import LoadModel
from ..core.params import JOINT_NAMES, SimParams
from ..core.rotation import axis_angle_quat, quat_multiply, quat_to_matrix
from ..core.swing import rope_angles, rope_direction
from ..errors import InputError, ParameterError

Vec3 = tuple[float, float, float]

SWING_STATES: tuple[str, ...] = (
    'theta_x', 'theta_y', 'rot_x', 'rot_y', 'rot_z',
    'theta_x_rate', 'theta_y_rate', 'omega_x', 'omega_y', 'omega_z',
)
HOOK_SWING_STATES: tuple[str, ...] = (
    'theta_x', 'theta_y', 'sling_x', 'sling_y', 'rot_x', 'rot_y', 'rot_z',
    'theta_x_rate', 'theta_y_rate', 'sling_x_rate', 'sling_y_rate', 'omega_x', 'omega_y', 'omega_z',
)
"""The swing states with a hook block (hook.mass > 0): the rope's angles (tip to hook), the sling's
(hook to the load's hook point, the same convention), the load's rotation, and their rates."""
RELATIVE_STEP = 1e-6
"""Central-difference step, relative to max(1, |value|) of each state and input."""
EQUILIBRIUM_TOLERANCE = 1e-9
"""Largest acceleration (rad/s^2) left at the equilibrium found."""


class OperatingPoint(NamedTuple):
    """Where to linearise: the crane at rest with its joints here, under a steady wind.

    Attributes:
        joints: (slew rad, telescope m, luff rad, winch m); None: the parameters' initial joints
            and rope length.
        wind: Steady wind at the anemometer, world frame, m/s (where the air goes).
    """

    joints: tuple[float, float, float, float] | None = None
    wind: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class LinearModel:
    """x' = A x + B u, y = C x + D u, in deviations from (x0, u0, y0); iterates as (A, B, C, D)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    x0: np.ndarray
    """The equilibrium's state."""
    u0: np.ndarray
    """The operating point's inputs (zero accelerations, the steady wind)."""
    y0: np.ndarray
    """The equilibrium's outputs."""
    orientation: tuple[float, float, float, float]
    """R_eq, the load's orientation at the equilibrium (unit quaternion w, x, y, z)."""

    def __iter__(self) -> Iterator[np.ndarray]:
        """Yield A, B, C, D (so that control.ss(*model) works)."""
        return iter((self.A, self.B, self.C, self.D))


def _exp_quat(r: np.ndarray) -> tuple[float, float, float, float]:
    angle = math.sqrt(float(r @ r))
    if angle < 1e-300:
        return (1.0, 0.0, 0.0, 0.0)
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), s * r[0], s * r[1], s * r[2])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))


def _inverse_right_jacobian(r: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Return rot' for body angular velocity w: J_r(rot)^-1 w, for R = R_eq Exp(rot)."""
    angle = math.sqrt(float(r @ r))
    rw = _cross(r, w)
    rrw = _cross(r, rw)
    if angle < 1e-6:
        k = 1.0 / 12.0
    else:
        k = 1.0 / angle**2 - (1.0 + math.cos(angle)) / (2.0 * angle * math.sin(angle))
    return w + 0.5 * rw + k * rrw


class _Coordinates:
    """The map from minimal coordinates to the core's state, and the right-hand side in them."""

    SWING: tuple[str, ...] = SWING_STATES
    ROT = slice(2, 5)
    UNKNOWNS: tuple[int, ...] = (0, 1, 2, 3)
    """The equilibrium's unknowns: the rope angles and the tilt (yaw is neutral)."""
    RESIDUALS: tuple[int, ...] = (5, 6, 7, 8)
    """The accelerations that vanish there."""

    def __init__(self, params: SimParams, op: OperatingPoint, joints: tuple[int, ...]) -> None:
        self.params = params
        self.joints = joints
        crane = params.crane
        self.q0 = np.array(op.joints if op.joints is not None else (
            crane.initial_slew, crane.initial_telescope, crane.initial_luff, params.rope.length), dtype=float)
        model = LoadModel(params)
        self.hook = np.array(model.hook)
        self.args = piece_args(params, model.consts)
        self.wind0 = np.array(op.wind, dtype=float)
        # The reference orientation: the initial yaw (Phi) of the parameters, level.
        self.q_eq: tuple[float, float, float, float] = axis_angle_quat(2, params.initial.bryant_angles[2])
        self.n = len(self.SWING) + 2 * len(joints)

    def joint_state(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, qd, qdd = self.q0.copy(), np.zeros(4), np.zeros(4)
        at = len(self.SWING)
        for k, j in enumerate(self.joints):
            q[j] = x[at + 2 * k]
            qd[j] = x[at + 1 + 2 * k]
            qdd[j] = u[k]
        return q, qd, qdd

    def full_state(self, x: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple:
        """Return the core's state y and the rope-end kinematics of minimal state x."""
        crane = self.params.crane
        tip, tip_v, tip_a = (np.array(v) for v in boom_tip(
            tuple(q), tuple(qd), tuple(qdd), crane.pivot_radius, crane.pivot_height))
        u, du_x, du_y = (np.array(v) for v in rope_direction(x[0], x[1]))
        chi, chi_d = q[3], qd[3]
        hook = tip + chi * u
        hook_v = tip_v + chi_d * u + chi * (du_x * x[5] + du_y * x[6])
        quat = quat_multiply(self.q_eq, _exp_quat(x[2:5]))
        r = np.array(quat_to_matrix(quat))
        w = x[7:10]
        y = np.empty(13)
        y[0:3] = hook - r @ self.hook
        y[3:6] = hook_v - r @ _cross(w, self.hook)
        y[6:10] = quat
        y[10:13] = w
        return y, r, tip, tip_v, tip_a, hook, hook_v

    def rhs(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Return x' for minimal state x and inputs u (joint accelerations, wind)."""
        q, qd, qdd = self.joint_state(x, u)
        y, r, tip, tip_v, tip_a, hook, hook_v = self.full_state(x, q, qd, qdd)
        args = self.args.copy()
        args[JOINTS[0]] = q
        args[JOINTS[1]] = qd
        args[JOINTS[2]] = qdd
        args[WIND] = u[len(self.joints):len(self.joints) + 3]
        dy = piece_rhs(0.0, y, args)
        w = x[7:10]
        w_dot = dy[10:13]
        hook_a = dy[3:6] + r @ _cross(w_dot, self.hook) + r @ _cross(w, _cross(w, self.hook))
        d, dd, ddd = hook - tip, hook_v - tip_v, hook_a - tip_a
        *_, tx_dd, ty_dd = rope_angles(tuple(d), tuple(dd), tuple(ddd))
        out = np.empty(self.n)
        out[0:2] = x[5:7]
        out[2:5] = _inverse_right_jacobian(x[2:5], w)
        out[5] = tx_dd
        out[6] = ty_dd
        out[7:10] = w_dot
        for k in range(len(self.joints)):
            out[10 + 2 * k] = x[11 + 2 * k]
            out[11 + 2 * k] = u[k]
        return out

    def outputs(self, x: np.ndarray) -> np.ndarray:
        q, qd, qdd = self.joint_state(x, np.zeros(len(self.joints)))
        y = self.full_state(x, q, qd, qdd)[0]
        return np.concatenate((y[0:3], x[0:2], [q[j] for j in self.joints]))


class _HookCoordinates(_Coordinates):
    """Minimal coordinates with a hook block: the rope's and the sling's angles, the load's rotation (core/hook.py)."""

    SWING = HOOK_SWING_STATES
    ROT = slice(4, 7)
    UNKNOWNS = (0, 1, 2, 3, 4, 5)
    RESIDUALS = (7, 8, 9, 10, 11, 12)

    def full_state(self, x: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple:
        """Return the core's state y (19) and the kinematics of the rope's and the sling's ends."""
        crane = self.params.crane
        tip, tip_v, tip_a = (np.array(v) for v in boom_tip(
            tuple(q), tuple(qd), tuple(qdd), crane.pivot_radius, crane.pivot_height))
        u1, du1_x, du1_y = (np.array(v) for v in rope_direction(x[0], x[1]))
        u2, du2_x, du2_y = (np.array(v) for v in rope_direction(x[2], x[3]))
        sling = self.params.hook.sling_length
        hook = tip + q[3] * u1
        hook_v = tip_v + qd[3] * u1 + q[3] * (du1_x * x[7] + du1_y * x[8])
        point = hook + sling * u2
        point_v = hook_v + sling * (du2_x * x[9] + du2_y * x[10])
        quat = quat_multiply(self.q_eq, _exp_quat(x[4:7]))
        r = np.array(quat_to_matrix(quat))
        w = x[11:14]
        y = np.empty(19)
        y[0:3] = point - r @ self.hook
        y[3:6] = point_v - r @ _cross(w, self.hook)
        y[6:10] = quat
        y[10:13] = w
        y[13:16] = hook
        y[16:19] = hook_v
        return y, r, tip, tip_v, tip_a, hook, hook_v, point, point_v

    def rhs(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Return x' for minimal state x and inputs u (joint accelerations, wind)."""
        q, qd, qdd = self.joint_state(x, u)
        y, r, tip, tip_v, tip_a, hook, hook_v, point, point_v = self.full_state(x, q, qd, qdd)
        args = self.args.copy()
        args[JOINTS[0]] = q
        args[JOINTS[1]] = qd
        args[JOINTS[2]] = qdd
        args[WIND] = u[len(self.joints):len(self.joints) + 3]
        dy = piece_rhs(0.0, y, args)
        w = x[11:14]
        w_dot = dy[10:13]
        hook_a = dy[16:19]
        point_a = dy[3:6] + r @ _cross(w_dot, self.hook) + r @ _cross(w, _cross(w, self.hook))
        *_, tx_dd, ty_dd = rope_angles(tuple(hook - tip), tuple(hook_v - tip_v), tuple(hook_a - tip_a))
        *_, sx_dd, sy_dd = rope_angles(tuple(point - hook), tuple(point_v - hook_v), tuple(point_a - hook_a))
        out = np.empty(self.n)
        out[0:4] = x[7:11]
        out[4:7] = _inverse_right_jacobian(x[4:7], w)
        out[7:11] = (tx_dd, ty_dd, sx_dd, sy_dd)
        out[11:14] = w_dot
        at = len(self.SWING)
        for k in range(len(self.joints)):
            out[at + 2 * k] = x[at + 1 + 2 * k]
            out[at + 1 + 2 * k] = u[k]
        return out

    def outputs(self, x: np.ndarray) -> np.ndarray:
        q, qd, qdd = self.joint_state(x, np.zeros(len(self.joints)))
        y = self.full_state(x, q, qd, qdd)[0]
        return np.concatenate((y[0:3], x[0:2], [q[j] for j in self.joints]))


def _jacobian(f, x: np.ndarray) -> np.ndarray:
    columns = []
    for i in range(x.size):
        step = RELATIVE_STEP * max(1.0, abs(x[i]))
        e = np.zeros(x.size)
        e[i] = step
        columns.append((f(x + e) - f(x - e)) / (2.0 * step))
    return np.array(columns).T


def _equilibrium(coords: _Coordinates, u0: np.ndarray) -> np.ndarray:
    """Return the minimal state at rest where the load hangs still (rope angles and tilt solved for)."""
    x = np.zeros(coords.n)
    for k, j in enumerate(coords.joints):
        x[len(coords.SWING) + 2 * k] = coords.q0[j]
    unknowns = list(coords.UNKNOWNS)
    residuals = list(coords.RESIDUALS)

    def residual(z: np.ndarray) -> np.ndarray:
        x[unknowns] = z
        f = coords.rhs(x, u0)
        return f[residuals]

    # The tilt of the body is about the horizontal axes; yaw is neutral (no restoring torque).
    sol = root(residual, np.zeros(len(unknowns)), method='hybr', options={'xtol': 1e-14})
    residual(sol.x)
    worst = float(np.max(np.abs(coords.rhs(x, u0))))
    if not worst <= EQUILIBRIUM_TOLERANCE:
        msg = (f'no hanging equilibrium found at joints {coords.q0.tolist()!r} and wind '
               f'{coords.wind0.tolist()!r} m/s (acceleration {worst:.3g} left)')
        raise ParameterError(msg)
    return x.copy()


def _check_fixed_base(params: SimParams) -> None:
    """Refuse a sea state or a tilt (base.*, core/base.py), naming the first parameter that sets one.

    On a heaving, rolling or pitching base the load has no hanging equilibrium to linearise about
    (the tip moves with time); the model here stands on a level base that is still, and a tilt is
    not carried into it.

    Raises:
        ParameterError: A harmonic of the sea state that acts (amplitude and period not 0) or a tilt.
    """
    base = params.base
    for motion, (amplitude, period, _) in (('heave', base.heave), ('roll', base.roll), ('pitch', base.pitch)):
        if amplitude != 0.0 and period > 0.0:
            msg = (f'linearize needs a base that stands still: base.{motion}.amplitude = {amplitude!r} '
                   f'(period {period!r} s) moves it, and a moving base has no hanging equilibrium')
            raise ParameterError(msg)
    if any(v != 0.0 for v in base.tilt):
        msg = (f'linearize needs a level base: base.tilt = {list(base.tilt)!r} rad is not carried into '
               'the model (set it to [0.0, 0.0])')
        raise ParameterError(msg)


def linearize(
    params: SimParams, operating_point: OperatingPoint | None = None, *, joints: Sequence[int | str] = ('slew',)
) -> LinearModel:
    """Return the linear model of the load about its hanging equilibrium (see the module doc).

    Args:
        params: The parameters (rope.model must be rigid).
        operating_point: Joints and steady wind (default: the initial joints, calm).
        joints: The joints whose position and velocity are states and acceleration an input.

    Raises:
        ParameterError: An elastic rope, a moving or tilted base (base.*), an unknown joint, or no
            equilibrium found.
    """
    if params.rope.model != 'rigid':
        msg = f"linearize needs rope.model 'rigid' (minimal coordinates), got {params.rope.model!r}"
        raise ParameterError(msg)
    _check_fixed_base(params)
    try:
        indices = tuple(joint_index(j) for j in joints)
    except InputError as exc:
        raise ParameterError(str(exc)) from None
    op = operating_point or OperatingPoint()
    coords = (_HookCoordinates if params.hook.enabled else _Coordinates)(params, op, indices)
    nj = len(indices)
    u0 = np.concatenate((np.zeros(nj), coords.wind0))
    x0 = _equilibrium(coords, u0)
    a = _jacobian(lambda x: coords.rhs(x, u0), x0)
    b = _jacobian(lambda u: coords.rhs(x0, u), u0)
    c = _jacobian(coords.outputs, x0)
    names = [JOINT_NAMES[j] for j in indices]
    states = (*coords.SWING, *(s for n in names for s in (n, f'{n}_rate')))
    inputs = (*(f'{n}_acceleration' for n in names), 'wind_x', 'wind_y', 'wind_z')
    outputs = ('x', 'y', 'z', 'theta_x', 'theta_y', *names)
    r = quat_multiply(coords.q_eq, _exp_quat(x0[coords.ROT]))
    return LinearModel(
        A=a, B=b, C=c, D=np.zeros((c.shape[0], b.shape[1])), states=states, inputs=inputs, outputs=outputs,
        x0=x0, u0=u0, y0=coords.outputs(x0), orientation=r,
    )


def _turn_z(angle: float) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    c, s = math.cos(angle), math.sin(angle)
    return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))), axis_angle_quat(2, angle)


def minimal_state(
    params: SimParams, model: LinearModel, y: np.ndarray, joint_positions: Sequence[float],
    joint_velocities: Sequence[float], *, joints: Sequence[int | str] = ('slew',), turn: bool = True,
) -> np.ndarray:
    """Return the model's state (deviation from x0) of a core state y with its joints (for feedback).

    With turn (and the slew among the joints), the load's state is first turned about the slew
    axis by the slew's deviation from the operating point, so that the swing is seen as the model
    sees it, in the crane's own directions (tangential and radial), wherever the crane has slewed
    to. The dynamics are invariant under that turn (gravity is along it) when the wind is calm or
    turns with the crane.

    Args:
        params: The parameters the model was made for.
        model: The model.
        y: The core's state (Simulation.state).
        joint_positions, joint_velocities: Simulation.joints.
        joints: The joints the model was made with.
        turn: Turn the state with the slew (see above).
    """
    if model.states[:len(HOOK_SWING_STATES)] == HOOK_SWING_STATES:
        msg = 'minimal_state takes a model without a hook block (hook.mass = 0)'
        raise ParameterError(msg)
    crane = params.crane
    q = np.asarray(joint_positions, dtype=float).copy()
    qd = np.asarray(joint_velocities, dtype=float)
    indices = [joint_index(j) for j in joints]
    slew_dev = 0.0
    if turn and 0 in indices:
        slew_dev = q[0] - model.x0[len(SWING_STATES) + 2 * indices.index(0)]
    if slew_dev != 0.0:
        rot, quat_turn = _turn_z(-slew_dev)
        y = y.copy()
        y[0:3] = rot @ y[0:3]
        y[3:6] = rot @ y[3:6]
        y[6:10] = quat_multiply(quat_turn, (float(y[6]), float(y[7]), float(y[8]), float(y[9])))
        q[0] -= slew_dev
    tip, tip_v, _ = (np.array(v) for v in boom_tip(
        tuple(q), tuple(qd), (0.0,) * 4, crane.pivot_radius, crane.pivot_height))
    hook_b = np.array(params.load.hook_offset)
    quat = (float(y[6]), float(y[7]), float(y[8]), float(y[9]))
    r: np.ndarray = np.array(quat_to_matrix(quat), dtype=float)
    w = y[10:13]
    d = y[0:3] + r @ hook_b - tip
    dd = y[3:6] + r @ _cross(w, hook_b) - tip_v
    tx, ty, tx_d, ty_d, _, _ = rope_angles(tuple(d), tuple(dd), (0.0, 0.0, 0.0))
    # rot: R_eq^T R as a rotation vector.
    qe = model.orientation
    rel = quat_multiply((qe[0], -qe[1], -qe[2], -qe[3]), quat)
    if rel[0] < 0.0:
        rel = (-rel[0], -rel[1], -rel[2], -rel[3])
    s = math.sqrt(rel[1] ** 2 + rel[2] ** 2 + rel[3] ** 2)
    angle = 2.0 * math.atan2(s, rel[0])
    rot = np.zeros(3) if s < 1e-300 else angle / s * np.array(rel[1:])
    q[0] += slew_dev
    x = np.concatenate(([tx, ty], rot, [tx_d, ty_d], w, [v for j in indices for v in (q[j], qd[j])]))
    return x - model.x0
