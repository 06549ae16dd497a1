"""The cycle_publisher node: a working cycle of trapezoidal joint moves, as joint commands.

A cycle is a list of moves (crane_wind_sim.control.Move): a joint, a start and an end time and a
speed. While a move runs its joint is commanded its speed, until RAMP_S before its end, then zero:
the simulator's actuators (whose acceleration limits give the paper's 0.5 s start-up and braking)
turn the steps into the paper's trapezoids, at rest at each move's end (control.cycle_velocities).
The default is the paper's cycle: slew, telescope, luff, then winch, 10 s each.

Parameters (read-only):
- `joints`, `starts`, `ends`, `speeds` (string[], double[] s, double[] s, double[] joint units/s):
  the moves, as parallel arrays; default the paper's cycle (control.PAPER_CYCLE).
- `ramp` (double, 0.5 s): the command of a move ends this long before the move does.
- `speed_scale` (double, 1.0): every speed multiplied by it.
- `start_time` (double, -1.0 s): the cycle's t = 0 at this time of the node's clock; negative: at
  the first reading of the clock (with use_sim_time, the first /clock message).
- `rate_hz` (double, 20.0): how often the commands are sent, on the node's clock. Keep it above
  2 / commands.timeout of the simulator (a dead-man control zeroes an older velocity command).
- `loop` (bool, false): start the cycle again at its end, forever.
- `start_on_request` (bool, false): wait for a call of `~/start` (std_srvs/Trigger) instead; the
  cycle's t = 0 is then the clock's time at the call. The call is refused while the node has no
  clock reading yet (with use_sim_time: no /clock came): a launcher can call it until it succeeds
  and know the node hears the simulator.
- `use_sim_time` (ROS's own): run on /clock, e.g. the simulator's with publish_clock: true.

Topic: `joint_commands` (sensor_msgs/JointState, reliable, depth 10; remap it, e.g. onto an
anti-sway controller's `operator/joint_commands`): one velocity entry per joint that the moves
name (NaN positions), stamped with the node's clock. Nothing is sent before the start; at the end
(without loop) one command of zeros is sent and the node is done: the executable then exits 0.

The commands as data, without ROS: command_at(moves, t) and command_schedule(moves, ...), for
tests that feed the simulator in lockstep (crane_wind_sim.testing).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from .. import stamps
from ..config import ParamSpec
from ..control import PAPER_CYCLE, RAMP_S, Move, cycle_velocities
from ..core import JOINT_NAMES, ParameterError
from ..core.checks import number
from ..messages import interface
from .executable import Usage, declare, run_node

NODE_NAME = 'cycle_publisher'
TOPIC = 'joint_commands'
MSGTYPE = 'sensor_msgs/msg/JointState'
DEFAULT_RATE_HZ = 20.0
_T = interface.TYPESTORE.types

CYCLE_LIMIT_S = 1.0e7
"""The latest start or end of a move, s from the cycle's start."""
CLOCK_LIMIT_S = 1.0e12
"""The largest start_time, s of the node's clock (a wall clock reads about 1.8e9 s)."""


def make_moves(
    joints: Sequence[str],
    starts: Sequence[float],
    ends: Sequence[float],
    speeds: Sequence[float],
    *,
    speed_scale: float = 1.0,
) -> tuple[Move, ...]:
    """Return the moves of parallel arrays, checked.

    Raises:
        ParameterError: Arrays of different lengths or empty, an unknown joint, a move that
            does not end after it starts, a non-finite number.
    """
    lengths = {len(joints), len(starts), len(ends), len(speeds)}
    if len(lengths) != 1:
        msg = (
            f'joints, starts, ends and speeds must have the same length, got {len(joints)}, '
            f'{len(starts)}, {len(ends)}, {len(speeds)}'
        )
        raise ParameterError(msg)
    if not joints:
        msg = 'a cycle needs at least one move (joints is empty)'
        raise ParameterError(msg)
    number('speed_scale', speed_scale)
    moves = []
    for joint, start, end, speed in zip(joints, starts, ends, speeds, strict=True):
        if joint not in JOINT_NAMES:
            msg = f'unknown joint {joint!r} in joints (known: {", ".join(JOINT_NAMES)})'
            raise ParameterError(msg)
        if not all(math.isfinite(x) for x in (start, end, speed)):
            msg = f'move of {joint}: start {start!r}, end {end!r} and speed {speed!r} must be finite'
            raise ParameterError(msg)
        number(f'move of {joint}: start', start, low=0.0, high=CYCLE_LIMIT_S, unit=' s')
        number(f'move of {joint}: end', end, low=0.0, high=CYCLE_LIMIT_S, unit=' s')
        number(f'move of {joint}: speed', speed * speed_scale)
        if not end > start >= 0.0:
            msg = f'move of {joint}: needs 0 <= start < end, got start {start!r} s, end {end!r} s'
            raise ParameterError(msg)
        moves.append(Move(joint, float(start), float(end), float(speed) * speed_scale))
    return tuple(moves)


def slew_move(angle: float, speed: float, *, start: float = 0.0, ramp: float = RAMP_S) -> Move:
    """Return the move that slews by angle (rad, signed) at |speed| (rad/s), braking in ramp s.

    The commanded step lasts |angle| / |speed|; the actuator's trapezoid (ramp up and down in
    ramp) then covers the angle exactly and comes to rest at the move's end.
    """
    if not speed > 0.0 or not math.isfinite(angle) or angle == 0.0:
        msg = f'slew_move needs a non-zero angle and a positive speed, got {angle!r} rad, {speed!r} rad/s'
        raise ParameterError(msg)
    return Move('slew', start, start + abs(angle) / speed + ramp, math.copysign(speed, angle))


def cycle_joints(moves: Sequence[Move]) -> list[str]:
    """Return the joints the moves name, in JOINT_NAMES order."""
    named = {m.joint for m in moves}
    return [j for j in JOINT_NAMES if j in named]


def cycle_end(moves: Sequence[Move]) -> float:
    """Return when the last move ends, s."""
    return max(m.end for m in moves)


def command_at(moves: Sequence[Move], t: float, *, stamp_ns: int = 0, ramp: float = RAMP_S) -> Any:
    """Return the joint command (rosbags sensor_msgs/JointState) of the cycle at its time t (s)."""
    joints = cycle_joints(moves)
    velocities = cycle_velocities(t, moves, ramp)
    stamp = stamps.stamp(stamp_ns, _T['builtin_interfaces/msg/Time'])
    return _T['sensor_msgs/msg/JointState'](
        header=_T['std_msgs/msg/Header'](stamp=stamp, frame_id=''),
        name=joints,
        position=np.full(len(joints), math.nan),
        velocity=np.array([velocities[JOINT_NAMES.index(j)] for j in joints], dtype=np.float64),
        effort=np.zeros(0, dtype=np.float64),
    )


def command_schedule(
    moves: Sequence[Move] = PAPER_CYCLE,
    *,
    rate_hz: float = DEFAULT_RATE_HZ,
    start_s: float = 0.0,
    ramp: float = RAMP_S,
    topic: str = f'/{TOPIC}',
) -> Iterator[tuple[int, str, Any]]:
    """Yield (sim time ns, topic, JointState) of the cycle as the node sends it, from start_s.

    The commands at start_s + k / rate_hz up to the cycle's end, then one of zeros at the end:
    the feed for a lockstep test (crane_wind_sim.testing.CraneSim.feed).
    """
    if not rate_hz > 0.0:
        msg = f'rate_hz must be positive, got {rate_hz!r}'
        raise ParameterError(msg)
    number('rate_hz', rate_hz, low=0.0, high=1.0e6, low_open=True, smallest=1.0e-3, unit=' Hz')
    number('start_s', start_s, low=0.0, high=CYCLE_LIMIT_S, unit=' s')
    period_ns = round(stamps.NS_PER_S / rate_hz)
    start_ns = stamps.from_seconds(start_s)
    end_ns = stamps.from_seconds(cycle_end(moves))
    k = 0
    while k * period_ns < end_ns:
        t_ns = start_ns + k * period_ns
        yield t_ns, topic, command_at(moves, stamps.to_seconds(k * period_ns), stamp_ns=t_ns, ramp=ramp)
        k += 1
    t_ns = start_ns + end_ns
    yield t_ns, topic, command_at(moves, stamps.to_seconds(end_ns), stamp_ns=t_ns, ramp=ramp)


PARAMETERS = (
    ParamSpec(name='joints', kind='string_array', default=[m.joint for m in PAPER_CYCLE],
              description='Joint of each move.', read_only=True),
    ParamSpec(name='starts', kind='double_array', default=[m.start for m in PAPER_CYCLE],
              description='Start of each move, s.', read_only=True),
    ParamSpec(name='ends', kind='double_array', default=[m.end for m in PAPER_CYCLE],
              description='End of each move (at rest), s.', read_only=True),
    ParamSpec(name='speeds', kind='double_array', default=[m.speed for m in PAPER_CYCLE],
              description='Commanded speed of each move, rad/s or m/s (signed).', read_only=True),
    ParamSpec(name='ramp', kind='double', default=RAMP_S,
              description='The command ends this long before its move, s.', read_only=True),
    ParamSpec(name='speed_scale', kind='double', default=1.0, description='Factor on every speed.', read_only=True),
    ParamSpec(name='start_time', kind='double', default=-1.0,
              description="Cycle t = 0 at this time of the node's clock, s; < 0: first clock reading.", read_only=True),
    ParamSpec(name='rate_hz', kind='double', default=DEFAULT_RATE_HZ,
              description='Command rate, Hz (node clock).', read_only=True),
    ParamSpec(name='loop', kind='bool', default=False, description='Repeat the cycle forever.', read_only=True),
    ParamSpec(name='start_on_request', kind='bool', default=False,
              description='Start at a call of ~/start.', read_only=True),
)
"""The node's parameters, as it declares them (the moves default to the paper's cycle)."""


class CyclePublisher(Node):
    """Publish a working cycle's joint commands on the node's clock (see the module doc)."""

    def __init__(self, **kwargs: Any) -> None:
        """Make the node; kwargs go to rclpy's Node (context, parameter_overrides, namespace...).

        Raises:
            ParameterError: The moves or another parameter are invalid.
        """
        super().__init__(NODE_NAME, **kwargs)
        values = declare(self, PARAMETERS)
        joints, starts, ends, speeds = (values[n] for n in ('joints', 'starts', 'ends', 'speeds'))
        self._ramp = float(values['ramp'])
        scale = float(values['speed_scale'])
        start = float(values['start_time'])
        rate = float(values['rate_hz'])
        self._loop = bool(values['loop'])
        self._on_request = bool(values['start_on_request'])
        if not 0.0 < rate <= 1000.0:
            msg = f'rate_hz must be in (0, 1000] Hz, got {rate!r}'
            raise ParameterError(msg)
        number('rate_hz', rate, low=0.0, high=1000.0, low_open=True, smallest=1.0e-3, unit=' Hz')
        number('start_time', start, low=-CLOCK_LIMIT_S, high=CLOCK_LIMIT_S, unit=' s')
        if not 0.0 <= self._ramp < 1.0e3:
            msg = f'ramp must be in [0, 1000) s, got {self._ramp!r}'
            raise ParameterError(msg)
        self._moves = make_moves(list(joints), list(starts), list(ends), list(speeds), speed_scale=scale)
        self._end_ns = stamps.from_seconds(cycle_end(self._moves))
        self._origin_ns: int | None = stamps.from_seconds(start) if start >= 0.0 else None
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._done = False
        self.sent = 0
        """Commands published so far."""
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._publisher = self.create_publisher(JointState, TOPIC, qos)
        self._timer = self.create_timer(1.0 / rate, self._tick)
        self._requested = not self._on_request
        self.create_service(Trigger, '~/start', self._on_start)
        self.get_logger().info(
            f'{len(self._moves)} moves of {", ".join(cycle_joints(self._moves))} over '
            f'{stamps.to_seconds(self._end_ns):g} s{" (looped)" if self._loop else ""}, at {rate:g} Hz in '
            f'{"sim" if self._sim_time else "wall"} time'
        )

    @property
    def moves(self) -> tuple[Move, ...]:
        """Return the cycle's moves."""
        return self._moves

    @property
    def done(self) -> bool:
        """Tell whether the cycle (not looped) has ended and its final zeros were sent."""
        return self._done

    def wait_acknowledged(self, timeout_s: float) -> bool:
        """Wait until the reliable subscribers have acknowledged every command; return whether they did."""
        return self._publisher.wait_for_all_acked(Duration(nanoseconds=stamps.from_seconds(timeout_s)))

    def cycle_time_ns(self, clock_ns: int) -> int | None:
        """Return the cycle's t (ns) at a time of the node's clock; None before the clock is read."""
        if self._origin_ns is None:
            return None
        return clock_ns - self._origin_ns

    def _clock_ns(self) -> int | None:
        """Return the node's clock, None before a /clock came (with use_sim_time)."""
        now = self.get_clock().now().nanoseconds
        return None if self._sim_time and now == 0 else now

    def _on_start(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        now = self._clock_ns()
        if self._requested:
            response.success, response.message = False, 'already started'
        elif now is None:
            response.success, response.message = False, 'no /clock yet'
        else:
            self._requested = True
            self._origin_ns = now
            response.success, response.message = True, f'started at t = {stamps.to_seconds(now):.3f} s'
            self._tick()
        return response

    def _tick(self) -> None:
        if self._done or not self._requested:
            return
        now = self._clock_ns()
        if now is None:
            return
        if self._origin_ns is None:
            self._origin_ns = now
        t = now - self._origin_ns
        if t < 0:
            return
        if self._loop:
            t %= self._end_ns
        elif t >= self._end_ns:
            self._send(self._end_ns, now)
            self._done = True
            self._timer.cancel()
            self.get_logger().info('cycle done')
            return
        self._send(t, now)

    def _send(self, t_ns: int, stamp_ns: int) -> None:
        msg = command_at(self._moves, stamps.to_seconds(t_ns), stamp_ns=stamp_ns, ramp=self._ramp)
        self._publisher.publish(interface.serialize(msg))
        self.sent += 1


def main(args: list[str] | None = None) -> int:
    """Run the node until the cycle ends (or, looped, until Ctrl-C or SIGTERM); return the exit code.

    Returns:
        0 after the cycle or a clean stop, 2 on invalid parameters.
    """
    return run_node(
        NODE_NAME, CyclePublisher, (ParameterError, InvalidParameterTypeException), args,
        done=lambda node: node.done,
        finish=lambda node: node.wait_acknowledged(2.0),  # the final zeros reach the subscribers first
        usage=usage,
    )


def usage() -> Usage:
    """Return what cycle_publisher --help tells."""
    return Usage(NODE_NAME, 'Sends a working cycle of trapezoidal joint moves as joint commands; exits at its end.',
                 PARAMETERS, [('out', TOPIC, MSGTYPE)], 'docs/testing-controllers.md')


if __name__ == '__main__':
    raise SystemExit(main())
