"""The anti_sway node: an anti-sway slew controller between an operator and the simulator.

It takes an operator's joint commands, shapes the slew velocity so that the load does not swing
when the slew stops, passes the other joints through, and commands the crane:

    operator/joint_commands --> anti_sway --> joint_commands --> crane_sim
                                   ^                                 |
                                   +---- joint_states, load/pose, ---+
                                         crane/boom_tip

Input shaping (shaper: zv or zvd): the operator's slew velocity u(t) becomes
sum_i A_i u(t - t_i), the impulses of control.shaping tuned to the load's swing frequency, which
the rope length gives: w = control.swing_frequency(L, hook_to_com, gyration_sq), L the winch
position of joint_states. When the frequency moves by more than retune_tolerance (relative) from
the one the shaper was tuned to, the shaper is re-tuned (the command history is kept). ZVD
tolerates about +-20 % of frequency error; it delays the end of a move by one swing period.

Feedback on the measured swing (swing_gain > 0): the horizontal offset of the load's centre of
mass from the boom tip (load/pose - crane/boom_tip), along the tip's direction of travel
(tangential), high-passed with time constant swing_highpass_s so that a steady offset (a steady
wind) moves nothing, adds swing_gain * offset / R to the slew velocity (R the tip's radius). For
a pendulum under a velocity-controlled suspension point this is damping of ratio about
swing_gain / (2 w). It acts on any slew swing, gusts' included, at the price of slewing a
little while the load swings.

Time: the stamps of the simulator's outputs (its sim time); no /clock is needed. The controller
runs at rate_hz on those stamps, at the ticks that are multiples of its period (every output
tick if 0): at each it samples the operator's latest command, updates the shaper and publishes.
In lockstep with steps_per_call a multiple of the period it answers each ~/step with exactly one
command, stamped with the step's last tick. It commands the slew from its first tick on (zero
until an operator moves it). An operator command older than operator_timeout (in that sim time)
counts as no command: zero slew input, other joints no longer passed through. When the outputs'
time goes back (the simulator's ~/reset) the shaper starts again; the operator's last command is
kept, as received at the new time.

Parameters (read-only): shaper (string: zvd, zv, none), damping_ratio, hook_to_com (m),
gyration_sq (m^2, I/m of the load about its swing axis), retune_tolerance, swing_gain (1/s),
swing_highpass_s (s), operator_timeout (s), rate_hz (Hz). Topics are relative to the namespace;
all reliable, depth 10 (the simulator's outputs are reliable).
"""

from __future__ import annotations

import bisect
import math
from collections import OrderedDict
from functools import partial
from typing import Any, NamedTuple

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from .. import stamps
from ..config import ParamSpec
from ..control import swing_frequency, zv_impulses, zvd_impulses
from ..core import JOINT_NAMES, InputError, ParameterError
from ..core.checks import number
from ..messages import interface
from .executable import Usage, declare, run_node

NODE_NAME = 'anti_sway'
OPERATOR_TOPIC = 'operator/joint_commands'
COMMAND_TOPIC = 'joint_commands'
JOINT_STATES_TOPIC = 'joint_states'
POSE_TOPIC = 'load/pose'
"""With swing_gain > 0 only, as TIP_TOPIC."""
TIP_TOPIC = 'crane/boom_tip'
JOINT_STATE = 'sensor_msgs/msg/JointState'
POSE = 'geometry_msgs/msg/PoseStamped'
POINT = 'geometry_msgs/msg/PointStamped'
SHAPERS = ('zvd', 'zv', 'none')
PAPER_HOOK_TO_COM = 0.425
"""m: the paper's 0.85 m high box hung at its top face."""
PAPER_GYRATION_SQ = (0.85**2 + 0.85**2) / 12.0
"""m^2: I/m of the paper's 2.21 x 0.85 x 0.85 m box about its long axis."""
_T = interface.TYPESTORE.types


class ControllerParams(NamedTuple):
    """The controller's settings, SI."""

    shaper: str = 'zvd'
    damping_ratio: float = 0.0
    hook_to_com: float = PAPER_HOOK_TO_COM
    """m."""
    gyration_sq: float = PAPER_GYRATION_SQ
    """m^2."""
    retune_tolerance: float = 0.01
    """Relative change of the swing frequency that re-tunes the shaper."""
    swing_gain: float = 0.0
    """1/s; 0 turns the feedback off."""
    swing_highpass_s: float = 10.0
    """s."""
    operator_timeout: float = 0.5
    """s of sim time."""
    rate_hz: float = 20.0
    """Hz of sim time; 0: at every output tick."""

    def checked(self) -> ControllerParams:
        """Return self if valid.

        Raises:
            ParameterError: A value out of range, naming it.
        """
        if self.shaper not in SHAPERS:
            msg = f'shaper must be one of {", ".join(SHAPERS)}, got {self.shaper!r}'
            raise ParameterError(msg)
        ranges = {
            'damping_ratio': (0.0, 0.99), 'hook_to_com': (0.0, 100.0), 'gyration_sq': (0.0, 1.0e4),
            'retune_tolerance': (0.0, 1.0), 'swing_gain': (0.0, 100.0),
            'swing_highpass_s': (1.0e-3, 1.0e6), 'operator_timeout': (1.0e-3, 1.0e6), 'rate_hz': (0.0, 1.0e4),
        }
        for name, (low, high) in ranges.items():
            number(name, getattr(self, name), low=low, high=high, smallest=1.0e-3 if name == 'rate_hz' else None)
        return self


def impulses(params: ControllerParams, omega: float) -> list[tuple[float, float]]:
    """Return the shaper's (time s, amplitude) impulses for swing frequency omega (rad/s)."""
    if params.shaper == 'zv':
        return zv_impulses(omega, params.damping_ratio)
    if params.shaper == 'zvd':
        return zvd_impulses(omega, params.damping_ratio)
    return [(0.0, 1.0)]


class ShapedCommand:
    """An online input shaper that can be re-tuned: out(t) = sum_i A_i u(t - t_i), u held.

    Unlike control.InputShaper it keeps the commands of the last keep_s seconds (at least of
    the longest shaper it has been tuned to), so that a re-tune to a longer shaper (a longer
    rope) still sees the past commands it needs.
    """

    def __init__(self, impulses_: list[tuple[float, float]], *, keep_s: float = 30.0) -> None:
        """Use these (time, amplitude) impulses; keep keep_s of command history."""
        self._times: list[float] = []
        self._values: list[float] = []
        self._keep = keep_s
        self.retune(impulses_)

    def retune(self, impulses_: list[tuple[float, float]]) -> None:
        """Use other impulses from now on."""
        self.impulses = sorted(impulses_)
        self._keep = max(self._keep, self.duration)

    @property
    def duration(self) -> float:
        """Return how long the shaper delays the end of a move, s."""
        return self.impulses[-1][0]

    def update(self, t: float, command: float) -> float:
        """Record the command at time t (non-decreasing) and return the shaped command."""
        self._times.append(t)
        self._values.append(command)
        horizon = t - self._keep
        cut = bisect.bisect_right(self._times, horizon + 1e-12) - 1  # keep u(horizon)
        if cut > 0:
            del self._times[:cut], self._values[:cut]
        return sum(a * self._value(t - ti) for ti, a in self.impulses)

    def _value(self, t: float) -> float:
        i = bisect.bisect_right(self._times, t + 1e-12) - 1
        return self._values[i] if i >= 0 else 0.0


class OperatorCommand(NamedTuple):
    """The operator's latest command, checked, and when it came (sim time of the controller)."""

    slew: float | None
    """Slew velocity, rad/s; None if it does not name the slew."""
    others: tuple[tuple[str, float, float], ...]
    """(joint, position, velocity) of the other joints (NaN for the unused one)."""
    received_ns: int


def operator_command(msg: Any, received_ns: int) -> OperatorCommand:
    """Return the operator's JointState as a command.

    Raises:
        InputError: Unknown or repeated joints, mismatched lengths, a slew position target (only
            the slew velocity is shaped), neither or both of position and velocity of a joint.
    """
    names = list(msg.name)
    pos = [float(x) for x in msg.position]
    vel = [float(x) for x in msg.velocity]
    for label, arr in (('position', pos), ('velocity', vel)):
        if arr and len(arr) != len(names):
            text = f'operator command has {len(names)} names but {len(arr)} {label} entries'
            raise InputError(text)
    if len(set(names)) != len(names) or any(n not in JOINT_NAMES for n in names):
        text = f'operator command names {names!r}; expected distinct joints of {", ".join(JOINT_NAMES)}'
        raise InputError(text)
    slew = None
    others = []
    for i, name in enumerate(names):
        p = pos[i] if pos else math.nan
        v = vel[i] if vel else math.nan
        if math.isfinite(p) == math.isfinite(v):
            text = f'operator command {name}: give one finite position or velocity (position {p!r}, velocity {v!r})'
            raise InputError(text)
        if name == 'slew':
            if not math.isfinite(v):
                text = 'operator command slew: a position target; the controller shapes slew velocities only'
                raise InputError(text)
            slew = v
        else:
            others.append((name, p, v))
    return OperatorCommand(slew, tuple(others), received_ns)


def tangential_offset(load: tuple[float, float, float], tip: tuple[float, float, float]) -> tuple[float, float]:
    """Return (offset along the tip's direction of travel for positive slew, m; tip radius, m).

    The slew axis is the world Z axis through the origin (REP 103 frame of the simulator).
    """
    radius = math.hypot(tip[0], tip[1])
    if radius < 1e-6:
        return 0.0, 0.0
    ex, ey = -tip[1] / radius, tip[0] / radius
    return (load[0] - tip[0]) * ex + (load[1] - tip[1]) * ey, radius


class SlewController:
    """The controller without ROS: feed it ticks, get slew commands (see the module doc)."""

    def __init__(self, params: ControllerParams) -> None:
        """Use these checked parameters."""
        self.params = params.checked()
        self.shaper: ShapedCommand | None = None
        self.omega: float | None = None
        self.retunes = 0
        """How often the shaper was re-tuned after the first tuning."""
        self._lowpass: float | None = None
        self._last_ns: int | None = None

    def tune(self, rope_length: float) -> bool:
        """Tune the shaper to a rope length (m); return whether it was (re-)tuned."""
        p = self.params
        omega = swing_frequency(max(rope_length, 1e-3), p.hook_to_com, p.gyration_sq)
        if self.omega is not None and abs(omega - self.omega) <= p.retune_tolerance * self.omega:
            return False
        if self.shaper is None:
            self.shaper = ShapedCommand(impulses(p, omega))
        else:
            self.shaper.retune(impulses(p, omega))
            self.retunes += 1
        self.omega = omega
        return True

    def command(self, time_ns: int, slew_input: float, swing: tuple[float, float] | None = None) -> float:
        """Return the slew velocity at time_ns for the operator's slew input (rad/s).

        Args:
            time_ns: Sim time, non-decreasing.
            slew_input: The operator's slew velocity now (0 without a fresh command).
            swing: (tangential offset m, tip radius m) measured now, for the feedback.
        """
        assert self.shaper is not None, 'tune() first'
        t = stamps.to_seconds(time_ns)
        out = self.shaper.update(t, slew_input)
        p = self.params
        if swing is not None and p.swing_gain > 0.0:
            offset, radius = swing
            if self._lowpass is None or self._last_ns is None:
                self._lowpass = offset
            else:
                dt = stamps.to_seconds(time_ns - self._last_ns)
                self._lowpass += (offset - self._lowpass) * min(1.0, dt / p.swing_highpass_s)
            if radius > 0.0:
                out += p.swing_gain * (offset - self._lowpass) / radius
        self._last_ns = time_ns
        return out


def _point(msg: Any) -> tuple[float, float, float]:
    return (float(msg.x), float(msg.y), float(msg.z))


class AntiSwayNode(Node):
    """The anti-sway slew controller node (see the module doc)."""

    def __init__(self, **kwargs: Any) -> None:
        """Make the node; kwargs go to rclpy's Node (context, parameter_overrides, namespace...).

        Raises:
            ParameterError: A parameter out of range.
        """
        super().__init__(NODE_NAME, **kwargs)
        self.controller = SlewController(ControllerParams(**declare(self, PARAMETERS)))
        p = self.controller.params
        self._period_ns = round(stamps.NS_PER_S / p.rate_hz) if p.rate_hz > 0.0 else 0
        self._next_ns: int | None = None
        self._operator: OperatorCommand | None = None
        self._now_ns = 0
        self._rope: float | None = None
        self._pending: OrderedDict[int, dict[str, Any]] = OrderedDict()
        self._feedback = p.swing_gain > 0.0
        self.sent = 0
        """Commands published so far."""
        self.last_sent: Any = None
        """The last command published (rosbags JointState)."""
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # The operator's subscription first: when an operator command and an output tick are
        # both waiting, the executor takes the command first (lockstep determinism).
        self.create_subscription(JointState, OPERATOR_TOPIC, self._on_operator, qos, raw=True)
        self.create_subscription(JointState, JOINT_STATES_TOPIC, partial(self._on_output, 'joints', JOINT_STATE),
                                 qos, raw=True)
        if self._feedback:
            self.create_subscription(PoseStamped, POSE_TOPIC, partial(self._on_output, 'pose', POSE), qos, raw=True)
            self.create_subscription(PointStamped, TIP_TOPIC, partial(self._on_output, 'tip', POINT), qos,
                                     raw=True)
        self._publisher = self.create_publisher(JointState, COMMAND_TOPIC, qos)
        rate = f'{p.rate_hz:g} Hz' if p.rate_hz > 0.0 else 'every tick'
        feedback = f', swing feedback gain {p.swing_gain:g} 1/s' if self._feedback else ''
        self.get_logger().info(f'{p.shaper} shaping of the slew at {rate} of sim time{feedback}')

    # Inputs --------------------------------------------------------------------------------

    def _on_operator(self, data: bytes) -> None:
        try:
            self._operator = operator_command(interface.deserialize(data, JOINT_STATE), self._now_ns)
        except InputError as exc:
            self.get_logger().warning(f'{OPERATOR_TOPIC}: ignored: {exc}', throttle_duration_sec=1.0)

    def _on_output(self, key: str, msgtype: str, data: bytes) -> None:
        try:
            msg = interface.deserialize(data, msgtype)
        except InputError as exc:
            self.get_logger().warning(f'{key}: ignored: {exc}', throttle_duration_sec=1.0)
            return
        stamp = stamps.stamp_ns(msg.header.stamp)
        parts = self._pending.setdefault(stamp, {})
        parts[key] = msg
        needed = ('joints', 'pose', 'tip') if self._feedback else ('joints',)
        if all(k in parts for k in needed):
            for old in [s for s in self._pending if s <= stamp]:
                done = self._pending.pop(old)
                if old == stamp:
                    self._on_tick(stamp, done)
        while len(self._pending) > 100:  # ticks whose other parts never came
            self._pending.popitem(last=False)

    # The loop ------------------------------------------------------------------------------

    def _on_tick(self, stamp: int, parts: dict[str, Any]) -> None:
        if stamp < self._now_ns:  # the simulator was reset: start again
            self.get_logger().info(f'time went back to {stamps.to_seconds(stamp):.3f} s: controller reset')
            self.controller = SlewController(self.controller.params)
            if self._operator is not None:
                self._operator = self._operator._replace(received_ns=stamp)
            self._next_ns = None
        self._now_ns = stamp
        joints = parts['joints']
        names = list(joints.name)
        if 'winch' in names:
            self._rope = float(joints.position[names.index('winch')])
        if self._rope is None:
            return
        if self.controller.tune(self._rope) and self.controller.retunes:
            omega = self.controller.omega
            assert omega is not None
            self.get_logger().info(
                f'rope {self._rope:.3f} m: re-tuned to {omega:.4f} rad/s (period {2 * math.pi / omega:.3f} s)')
        if self._period_ns:
            if self._next_ns is None:
                self._next_ns = -(-stamp // self._period_ns) * self._period_ns
            if stamp < self._next_ns:
                return
            self._next_ns = (stamp // self._period_ns + 1) * self._period_ns
        operator = self._operator
        fresh = operator is not None and (
            stamp - operator.received_ns <= stamps.from_seconds(self.controller.params.operator_timeout))
        slew_input = operator.slew if fresh and operator is not None and operator.slew is not None else 0.0
        swing = None
        if self._feedback:
            pose, tip = parts['pose'].pose.position, parts['tip'].point
            swing = tangential_offset(_point(pose), _point(tip))
        slew = self.controller.command(stamp, slew_input, swing)
        self._publish(stamp, slew, operator.others if fresh and operator is not None else ())

    def _publish(self, stamp: int, slew: float, others: tuple[tuple[str, float, float], ...]) -> None:
        names = ['slew'] + [o[0] for o in others]
        msg = _T['sensor_msgs/msg/JointState'](
            header=_T['std_msgs/msg/Header'](
                stamp=stamps.stamp(stamp, _T['builtin_interfaces/msg/Time']), frame_id=''),
            name=names,
            position=np.array([math.nan] + [o[1] for o in others], dtype=np.float64),
            velocity=np.array([slew] + [o[2] for o in others], dtype=np.float64),
            effort=np.zeros(0, dtype=np.float64),
        )
        self._publisher.publish(interface.serialize(msg))
        self.sent += 1
        self.last_sent = msg


_DESCRIPTIONS = {
    'shaper': 'Input shaper of the slew: zvd, zv or none.',
    'damping_ratio': 'Damping ratio of the swing the shaper is tuned to.',
    'hook_to_com': "Distance from the hook to the load's centre of mass, m.",
    'gyration_sq': 'I/m of the load about its swing axis through its centre of mass, m^2 (0: point mass).',
    'retune_tolerance': 'Re-tune the shaper when the swing frequency moves by more than this (relative).',
    'swing_gain': 'Feedback of the high-passed tangential swing offset to the slew, 1/s (0: off).',
    'swing_highpass_s': "Time constant of the swing feedback's high-pass filter, s.",
    'operator_timeout': 'An operator command older than this (sim time) counts as none, s.',
    'rate_hz': 'Control rate on the sim time of the outputs, Hz (0: every tick).',
}


PARAMETERS = tuple(
    ParamSpec(name=name, kind='string' if isinstance(default, str) else 'double', default=default,
              description=_DESCRIPTIONS[name], read_only=True)
    for name, default in ControllerParams()._asdict().items()
)
"""The node's parameters, as it declares them: ControllerParams' fields and defaults."""


def usage() -> Usage:
    """Return what anti_sway --help tells."""
    topics = [('in', OPERATOR_TOPIC, JOINT_STATE), ('in', JOINT_STATES_TOPIC, JOINT_STATE),
              ('in', f'{POSE_TOPIC} (swing_gain > 0)', POSE), ('in', f'{TIP_TOPIC} (swing_gain > 0)', POINT),
              ('out', COMMAND_TOPIC, JOINT_STATE)]
    return Usage(NODE_NAME, "An anti-sway slew controller between an operator's joint commands and the crane.",
                 PARAMETERS, topics, 'docs/testing-controllers.md')


def main(args: list[str] | None = None) -> int:
    """Run the controller until Ctrl-C or SIGTERM; return the exit code (2 on bad parameters or arguments)."""
    return run_node(NODE_NAME, AntiSwayNode, (ParameterError, InvalidParameterTypeException), args, usage=usage)


if __name__ == '__main__':
    raise SystemExit(main())
