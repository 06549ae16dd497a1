"""The ROS 2 node: the crane and its load, live, at a fixed rate.

The node converts and holds; the core computes. Subscriptions take raw CDR bytes, turn them into
messages (interface.deserialize) and queue them. Each tick (the steady-clock timer, or a ~/step
call in lockstep) applies the pending parameter changes, then every queued input in arrival order
(as the offline simulator applies, before a tick, every input whose time has come), steps the
core once by the fixed dt = 1/rate_hz, and publishes the outputs' CDR bytes, stamped in sim time.
A tick is one kernel call for the physics and its record (Simulation.advance) and one
for the bytes of every output taken (cdr.RowPacker); the Snapshot is made only when asked for
(diagnostics, markers, TF). On a VM every wake-up starts with cold caches, so what a tick touches
costs more than what it computes: it touches as little as it can.

Timing. The ticks run in a thread of their own (loop.py), not on an executor timer: the
executor's thread serves messages, services, parameters and diagnostics. One lock keeps a tick
and those callbacks apart; messages only take a second one, held for a moment around the input
queue, so they are queued at once even while ticks run. real_time_factor > 0: a tick every dt / real_time_factor on the
steady clock, one per wake-up as a rule; a late wake-up makes up the ticks due, a loop that
cannot keep up gives ticks up and reports them as overruns (schedule.py). real_time_factor = 0
(as fast as possible): ticks for up to BATCH_S of steady time at a go, then the lock is let go
for the callbacks waiting on it. lockstep: no loop thread; each ~/step call runs steps_per_call
ticks and answers when they are published.

Inputs are never trusted: a malformed or invalid message (interface.InputError) is counted on its
topic, logged at most once a second per topic, reported on /diagnostics and otherwise ignored. A
tick the integrator cannot do publishes nothing and keeps the last good state (ERROR on
/diagnostics); a snapshot with a non-finite number is never published. A divergence (the core's
DivergenceError: a non-finite state, or more kinetic energy than the parameters allow) halts the
loop on the last good state, ERROR on /diagnostics naming the cause, until ~/reset: ticks then
still take parameters and inputs but step nothing and publish nothing.
"""

from __future__ import annotations

import math
import threading
import time
import traceback
from collections import deque
from collections.abc import Iterator
from functools import partial
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.qos_overriding_options import QoSOverridingOptions
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from std_srvs.srv import SetBool, Trigger

from .. import config, stamps
from ..control import trajectory as tr
from ..control.joy import JoyMap, Joystick
from ..core import (
    JOINT_NAMES,
    Applied,
    DivergenceError,
    InputError,
    IntegrationError,
    ParameterError,
    Simulation,
    Snapshot,
    safety,
)
from ..core.kernel import MIN_TIP_HEIGHT
from ..core.snapshot import empty_records, records
from ..core.wind import GustMeter
from ..messages import cdr, interface, markers, urdf
from . import convert, diagnostics, parameters, sim_interfaces, tf, trajectories, wind
from .diagnostics import Counts, TopicCounter
from .loop import Loop
from .schedule import Schedule, percentiles

BATCH_S = 0.01
"""Longest run of ticks at a go when running as fast as possible, s."""
YIELD_S = 0.0002
"""Pause after each such run, for the callbacks waiting on the lock, s."""
CATCH_UP = 10
"""Most ticks one wake-up of the loop runs to make up for a late one..."""
CATCH_UP_S = 0.1
"""... or, if more, as many as fill this time, s: a stall up to this long costs no sim time."""
LISTENERS_S = 0.05
"""How often the loop looks up which outputs have subscribers, s of steady time (real time only)."""
IDLE_S = 0.1
"""Longest sleep of the loop while paused, s (a resumption wakes it at once)."""
QUEUE_SIZE = 10_000
"""Inputs held between ticks; past this the oldest are dropped (and counted)."""
LOG_PERIOD_S = 1.0
"""At most one log line per input topic and kind of problem in this time, s."""

_STILL = Applied((), (), (0.0, 0.0, 0.0))
"""What ~/applied/base_acceleration takes as announced before its first message: a base at rest."""
_CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
JOY_TOPIC = 'joy'
"""An operator's joystick (sensor_msgs/Joy, as joy_node publishes it), mapped by joy.* parameters."""
_DESCRIPTION_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""robot_description's QoS, as robot_state_publisher's: a late subscriber gets the last URDF."""


def _qos(kind: str) -> QoSProfile:
    """Return a new profile of an interface QoS kind ('sensor', 'command', 'output' or 'applied').

    A new one each time: rclpy's QoS overriding writes the overrides into the profile it is given.
    """
    if kind == 'applied':
        return QoSProfile(
            depth=interface.APPLIED_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
    if kind == 'sensor':
        s = qos_profile_sensor_data
        return QoSProfile(depth=s.depth, reliability=s.reliability, history=s.history, durability=s.durability)
    return QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def _floats(snap: Snapshot) -> Iterator[float]:
    for field in snap:
        if isinstance(field, tuple):
            yield from field
        else:
            yield field


def is_finite(snap: Snapshot) -> bool:
    """Return whether every number of a snapshot is finite."""
    return all(map(math.isfinite, _floats(snap)))


class CraneSimNode(Node):
    """The crane, the rope and the load under wind, stepped at a fixed rate (see the module doc)."""

    def __init__(self, **kwargs: Any) -> None:
        """Build the node; keyword arguments go to rclpy's Node (context, parameter_overrides, ...).

        Raises:
            ParameterError: An unknown parameter, or an invalid value at start.
        """
        super().__init__(config.NODE_NAME, **kwargs)
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise

    # Set-up ------------------------------------------------------------------------------

    def _setup(self) -> None:
        values = parameters.start_values({n: p.value for n, p in self._parameter_overrides.items()})
        checked = parameters.check(values)
        self._values = values
        self._lift = checked.lift
        self._markers = checked.markers
        self._markers_period = checked.markers_period_ns
        self._markers_last: int | None = None
        self._declare(values)

        self._sim = Simulation(checked.sim)
        self._frame_id: str = values['frame_id']
        self._load_frame_id: str = values['load_frame_id']
        self._encoder = cdr.OutputEncoder(frame_id=self._frame_id, load_frame_id=self._load_frame_id)
        # A throw-away tick first, down the path the loop takes: with numba its functions compile
        # (or load from the cache) now, at start, and not in the first tick of the loop.
        warm = Simulation(checked.sim)
        self._encoder.row_packer(list(interface.outputs(values))).pack(warm.time_ns, warm.advance().rows[0])
        self._packer = self._encoder.row_packer(())
        self._clock_packer = cdr.ClockPacker()
        self._row = empty_records(1)[0]
        """The record of the last good tick (what _last_snapshot() shows once a tick is done)."""
        self._lockstep: bool = values['lockstep']
        self._rtf: float = values['real_time_factor']
        self._pending = False
        self._paused = False
        self._stopped = False
        """Paused since a stop (the standard's STATE_STOPPED), until a tick or a play."""
        self._lock = threading.RLock()
        """Held by a tick, and by every callback that reads or changes what a tick uses."""
        self._inbox = threading.Lock()
        """Held briefly around the input queue and the topics' counts, never over a tick: a
        message is queued at once even while a tick (or a run of them) is going on."""
        self._queue: deque[tuple[str, Any, int]] = deque(maxlen=QUEUE_SIZE)
        """(key, message, steady time it arrived, ns) in arrival order."""
        self._input_waits: deque[int] = deque(maxlen=1000)
        """Steady time from an input's arrival to the start of the tick that applied it, ns."""
        self._throttle = diagnostics.Throttle(round(LOG_PERIOD_S * 1e9))

        # Wind sources: 0 is wind/speed + wind/velocity, then the further anemometers.
        self._anemometers = checked.anemometers
        self._fusion = bool(self._anemometers)
        self._source = {'wind_speed': 0, 'wind_velocity': 0}
        self._kind = {'wind_speed': 'speed', 'wind_velocity': 'velocity'}
        self._winds = wind.WindInputs([None, *(a.height for a in self._anemometers)])
        self._tip_gust = GustMeter()
        self._tip_speed: float | None = None
        self._counters = {key: TopicCounter(t.name) for key, t in interface.INPUTS.items()}
        self._counters['joint_trajectory'] = TopicCounter(trajectories.TOPIC)
        self._counters['joy'] = TopicCounter(JOY_TOPIC)
        self._joystick = Joystick(JoyMap.from_values(values))
        for i, a in enumerate(self._anemometers):
            key = f'anemometer:{i}'
            self._source[key] = i + 1
            self._kind[key] = a.kind
            self._counters[key] = TopicCounter(a.topic)

        # Loop figures: since start, and since the last diagnostics report.
        self._schedule = Schedule(self._period_ns(), catch_up=CATCH_UP, catch_up_ns=CATCH_UP_S * 1e9)
        self._ticks = 0
        self._failed = 0
        self._error = ''
        self._diverged = ''
        self._overruns_mark = 0
        self._tick_ns_sum = 0
        self._tick_ns_max = 0
        self._ticks_in_report = 0
        self._report_steady = self._now()
        self._report_sim = 0
        self._last: Snapshot | None = self._good(self._sim.snapshot())
        """The last good snapshot, made from self._row when it is first asked for (None: not yet)."""
        self._last_time: int | None = None
        """Sim time of self._row; None while self._last holds the snapshot before any tick."""

        try:
            self._create_entities()
        except Exception as exc:  # rclpy raises assorted types for bad qos_overrides values
            msg = f'invalid QoS override: {exc}'
            raise ParameterError(msg) from None
        leftover = sorted(n for n in self._parameter_overrides if not self.has_parameter(n))
        if leftover:
            declared = self.list_parameters([], 0).names
            names = ', '.join(f'{n!r}{config.did_you_mean(n, declared)}' for n in leftover)
            msg = f'unknown parameter{"s" if len(leftover) > 1 else ""} {names} (no such topic or QoS policy)'
            raise ParameterError(msg)
        self._tf = tf.broadcaster(self, values, self._sim.params.load.hook_offset)  # type: ignore[arg-type]  # set by LoadParams
        self._publish_description()
        self._standard = sim_interfaces.offer(self, self.get_logger().info)
        self._follower = tr.Follower(gain=values['trajectory.position_gain'],
                                     stopped_velocity=values['trajectory.stopped_velocity_tolerance'])
        self._trajectory_number = 0
        self._follow_server = trajectories.offer(self, self.get_logger().info)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)

        rate = values['diagnostics_rate_hz']
        if rate > 0.0:
            self.create_timer(1.0 / rate, self._on_diagnostics, clock=Clock(clock_type=ClockType.STEADY_TIME))
        mode = 'lockstep' if self._lockstep else f'real_time_factor {self._rtf:g}'
        more = f', {len(self._anemometers)} further anemometer(s)' if self._anemometers else ''
        self.get_logger().info(f'running at {checked.sim.integrator.rate_hz:g} Hz, {mode}{more}')
        self._loop: Loop | None = None
        if not self._lockstep:
            self._loop = Loop(self._run_due, name='crane_sim loop', on_error=self._on_loop_error)
            self._loop.start()

    def destroy_node(self) -> None:
        """Stop the loop's thread (after its tick in progress), then destroy the node."""
        loop = getattr(self, '_loop', None)
        if loop is not None:
            loop.stop()
        super().destroy_node()

    def _declare(self, values: dict[str, Any]) -> None:
        for spec in config.PARAMETERS:
            value = values[spec.name]
            if isinstance(value, list) and not value:
                # rclpy cannot tell the type of an empty list: declared typed but unset (= []).
                self.declare_parameter(spec.name, parameters.TYPES[spec.kind], parameters.descriptor(spec), True)
            else:
                self.declare_parameter(spec.name, value, parameters.descriptor(spec), True)

    def _create_entities(self) -> None:
        for key, topic in interface.INPUTS.items():
            self._subscribe(key, topic.name, topic.msgtype, _qos(topic.qos))
        for i, a in enumerate(self._anemometers):
            self._subscribe(f'anemometer:{i}', a.topic, wind.WIND_TYPES[a.kind], _qos('sensor'))
        self._subscribe('joint_trajectory', trajectories.TOPIC, 'trajectory_msgs/msg/JointTrajectory', _qos('command'))
        self._subscribe('joy', JOY_TOPIC, 'sensor_msgs/msg/Joy', _qos('sensor'))
        self._publishers_by_key = {
            key: self.create_publisher(
                convert.message_class(topic.msgtype), topic.name, _qos(topic.qos),
                qos_overriding_options=QoSOverridingOptions.with_default_policies(),
            )
            for key, topic in interface.outputs(self._values).items()
        }
        self._applied_publishers = self._create_applied_publishers()
        self._announced: Applied | None = None
        """What ~/applied/* last said the ticks take (None: nothing yet, or since ~/reset)."""
        self._announced_values: dict[str, Any] | None = None
        self._listened: list[Any] = []
        """The publishers of self._packer's outputs, in its order (rclpy's handles: publish_raw)."""
        self._listened_at = -math.inf
        self._packer_keys: list[str] = []
        self._packer_tf = False
        """Whether self._packer packs /tf (last)."""
        self._markers_publisher = (
            self.create_publisher(
                convert.message_class(markers.TOPIC.msgtype), markers.TOPIC.name, _qos(markers.TOPIC.qos),
                qos_overriding_options=QoSOverridingOptions.with_default_policies(),
            )
            if self._markers_period is not None else None
        )
        self._clock_publisher = (
            self.create_publisher(ClockMsg, '/clock', _CLOCK_QOS) if self._values['publish_clock'] else None
        )
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._description_publisher = self.create_publisher(String, urdf.TOPIC, _DESCRIPTION_QOS)
        self._description = ''
        self.create_service(Trigger, '~/step', self._on_step)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)

    def _create_applied_publishers(self) -> dict[str, Any]:
        """Return new ~/applied/* publishers: transient local, with no history.

        Their QoS is not overridable: validate's exact replay needs every message they send.
        """
        return {
            key: self.create_publisher(convert.message_class(topic.msgtype), topic.name, _qos(topic.qos))
            for key, topic in interface.APPLIED.items()
        }

    def _subscribe(self, key: str, topic: str, msgtype: str, qos: QoSProfile) -> None:
        self.create_subscription(
            convert.message_class(msgtype), topic, partial(self._on_message, key, msgtype), qos,
            raw=True, qos_overriding_options=QoSOverridingOptions.with_default_policies(),
        )

    # Public view (tests, benchmarks) -----------------------------------------------------

    @property
    def simulation(self) -> Simulation:
        """Return the simulation (to read; the node alone steps it)."""
        return self._sim

    @property
    def ticks(self) -> int:
        """Return the number of good ticks since start."""
        return self._ticks

    @property
    def schedule(self) -> Schedule:
        """Return the real-time schedule, with its timing figures."""
        return self._schedule

    def counts(self) -> dict[str, Counts]:
        """Return what each input topic received, keyed as INPUTS ('anemometer:<i>' for the rest)."""
        with self._inbox:
            return {key: c.counts() for key, c in self._counters.items()}

    # Inputs ------------------------------------------------------------------------------

    def _now(self) -> int:
        return time.monotonic_ns()  # the steady clock (ROS's steady time is the same clock)

    def _log(self, key: str, text: str) -> None:
        held = self._throttle.ready(key, self._now())
        if held is not None:
            more = f' ({held} more since the last report)' if held else ''
            self.get_logger().warning(f'{text}{more}')

    def _on_message(self, key: str, msgtype: str, data: bytes) -> None:
        arrived = self._now()
        try:
            msg = interface.deserialize(data, msgtype)
        except InputError as exc:
            with self._inbox:
                self._counters[key].received += 1
            self._bad(key, str(exc))
            return
        with self._inbox:
            self._counters[key].received += 1
            if len(self._queue) == self._queue.maxlen:
                self._counters[self._queue[0][0]].dropped += 1
            self._queue.append((key, msg, arrived))

    def _bad(self, key: str, text: str) -> None:
        counter = self._counters[key]
        with self._inbox:
            counter.fail(text)
        self._log(f'{key}:bad', f'{counter.topic}: bad message ignored: {text}')

    def _apply(self, key: str, msg: Any) -> None:
        if key == 'joint_trajectory':
            self._take_trajectory(msg)
            return
        if key == 'joy':
            self._take_joy(msg)
            return
        try:
            if key in self._kind:
                self._apply_wind(key, msg)
                return
            warnings = interface.apply_input(
                self._sim, key, msg,
                command_interface=self._values['command_interface'],
                joint_interfaces=interface.command_interfaces(self._values), frame_id=self._frame_id,
            )
        except InputError as exc:
            self._bad(key, str(exc))
            return
        self._clamped(key, warnings)

    def _clamped(self, key: str, warnings: list[str]) -> None:
        """Count and log (at most once a second) the commands of a topic clamped to the limits."""
        counter = self._counters[key]
        for text in warnings:
            with self._inbox:
                counter.clamp(text)
            self._log(f'{key}:clamped', f'{counter.topic}: {text}')

    def _take_joy(self, msg: Any) -> None:
        """Joystick axes to velocity commands (control/joy.py), while its dead-man is held."""
        try:
            commands = self._joystick.commands(list(msg.axes), list(msg.buttons))
        except InputError as exc:
            self._bad('joy', str(exc))
            return
        self._clamped('joy', [w for name, velocity in commands
                              for w in interface.command_joint(self._sim, name, 'velocity', velocity)])

    def _take_trajectory(self, msg: Any) -> None:
        stamp = msg.header.stamp
        try:
            self._start_trajectory(list(msg.joint_names), trajectories.points_of(msg),
                                   stamp_ns=stamps.stamp_ns(stamp))
        except tr.Refused as exc:
            self._bad('joint_trajectory', str(exc))

    def _start_trajectory(self, names: list[str], points: list[tr.Point], *, stamp_ns: int,
                          path: dict[int, tr.Tolerance] | None = None, goal: dict[int, tr.Tolerance] | None = None,
                          goal_time_ns: int = 0) -> int:
        """Check and start a trajectory (the lock held); return its number."""
        snap = self._last_snapshot() or self._sim.snapshot()
        trajectory = tr.Trajectory.make(names, points, start_ns=stamp_ns, now_ns=self._sim.time_ns,
                                        limits=self._sim.params.crane.limits, positions=snap.joint_positions,
                                        velocities=snap.joint_velocities)
        self._follower.start(trajectory, path=path, goal=goal, goal_time_ns=goal_time_ns)
        self._trajectory_number += 1
        if self._follow_server is not None:
            self._follow_server.ticked()  # a goal it preempted ends now
        return self._trajectory_number

    def _follow(self) -> None:
        """Command the joints of the trajectory being followed, before the tick."""
        snap = self._last_snapshot() or self._sim.snapshot()
        for j, mode, value in self._follower.command(self._sim.time_ns, snap.joint_positions, snap.joint_velocities):
            name = JOINT_NAMES[j]
            if mode == 'velocity':
                self._sim.command_velocity(name, value)
            else:
                self._sim.command_position(name, value)
        if not self._follower.running:  # its last commands (targets) given: they hold by themselves
            self._follower.trajectory = None
        if self._follow_server is not None:
            self._follow_server.ticked()

    # Trajectories (trajectories.py) -------------------------------------------------------

    def follow(self, names: list[str], points: list[tr.Point], *, stamp_ns: int,
               path: dict[int, tr.Tolerance] | None = None, goal: dict[int, tr.Tolerance] | None = None,
               goal_time_ns: int = 0) -> int:
        """Start following a trajectory; return its number.

        Raises:
            tr.Refused: It cannot be followed (the code and text say why).
        """
        with self._lock:
            return self._start_trajectory(names, points, stamp_ns=stamp_ns, path=path, goal=goal,
                                          goal_time_ns=goal_time_ns)

    def trajectory_status(self, number: int) -> tuple[tuple[int, str] | None, tr.Sample | None]:
        """Return (outcome, last sample) of trajectory number; preempted if another one came since."""
        with self._lock:
            if number != self._trajectory_number:
                return (tr.INVALID_GOAL, tr.PREEMPTED), None
            return self._follower.outcome, self._follower.last

    def cancel_trajectory(self, number: int) -> None:
        """Cancel trajectory number if it is the one followed; its joints hold."""
        with self._lock:
            if number == self._trajectory_number and self._follower.running:
                snap = self._last_snapshot() or self._sim.snapshot()
                self._follower.cancel(snap.joint_positions)

    def _apply_wind(self, key: str, msg: Any) -> None:
        p = self._sim.params
        vector = wind.wind_vector(self._kind[key], msg, direction=p.inputs.wind_direction, frame_id=self._frame_id)
        now = self._sim.time_ns
        if not self._fusion:
            interface.apply_input(self._sim, key, msg, frame_id=self._frame_id)
            self._winds.update(0, vector, now)
            return
        if p.aero.anemometer_mount == 'boom_tip':
            last = self._last_snapshot()
            snap = last if last is not None else self._sim.snapshot()
            reference = max(snap.boom_tip[2], MIN_TIP_HEIGHT)
        else:
            reference = p.aero.anemometer_height
        fused = wind.fuse_with(
            self._winds, self._source[key], vector, now, timeout=p.inputs.wind_timeout,
            reference_height=reference, exponent=p.aero.profile_exponent, profile=p.aero.profile,
        )
        self._sim.set_wind(fused)

    # Parameters --------------------------------------------------------------------------

    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        try:
            parameters.check(parameters.merged(self._values, changes))
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, changes: list[Parameter]) -> None:
        with self._lock:
            self._values = parameters.merged(self._values, changes)
            self._pending = True
        if any(p.name in urdf.URDF_PARAMETERS for p in changes):
            self._publish_description()
        if self._loop is not None:
            self._loop.wake()  # a new real_time_factor takes effect now, not after the old period

    def _publish_description(self) -> None:
        """Publish the crane's URDF on robot_description (latched) if it differs from the last."""
        topics = {key: self.resolve_topic_name(name) for key, name in
                  (('joint_commands', interface.INPUTS['joint_commands'].name),
                   ('joint_states', interface.OUTPUTS['joint_states'].name))}
        text = urdf.crane_urdf(self._values, topics)
        if text != self._description:
            self._description = text
            self._description_publisher.publish(String(data=text))

    def _apply_pending(self) -> None:
        if not self._pending:
            return
        self._pending = False
        checked = parameters.check(self._values)
        self._lift = checked.lift
        self._markers = checked.markers
        if checked.sim != self._sim.params:
            self._sim.set_params(checked.sim)
        rtf = self._values['real_time_factor']
        if rtf != self._rtf:
            self._rtf = rtf
            self._schedule.restart(self._period_ns())
        self._joystick.map = JoyMap.from_values(self._values)
        self._follower.gain = self._values['trajectory.position_gain']
        self._follower.stopped_velocity = self._values['trajectory.stopped_velocity_tolerance']

    def _period_ns(self) -> float:
        """Return the tick timer's period, ns (0: as fast as possible)."""
        if self._rtf == 0.0:
            return 0.0
        return self._sim.params.integrator.dt_ns / self._rtf

    # The loop ----------------------------------------------------------------------------

    def _good(self, snap: Snapshot) -> Snapshot | None:
        return snap if is_finite(snap) else None

    def _last_snapshot(self) -> Snapshot | None:
        """Return the snapshot of the last good tick (or before any, the start's), None if none is good."""
        if self._last is None and self._last_time is not None:
            self._last = Snapshot.of(self._last_time, self._row)
        return self._last

    def _tick(self) -> bool:
        """Apply pending parameters and queued inputs, step the core once, publish; return success."""
        start = self._now()
        self._apply_pending()
        if self._queue:
            with self._inbox:
                queued, self._queue = self._queue, deque(maxlen=QUEUE_SIZE)
            for key, msg, arrived in queued:
                self._input_waits.append(start - arrived)
                self._apply(key, msg)
        tip_speed = wind.horizontal_speed(self._sim.boom_tip_wind())
        if tip_speed != self._tip_speed:
            self._tip_gust.add(self._sim.time_ns, tip_speed)
            self._tip_speed = tip_speed
        if self._diverged:
            return False
        if self._follower.trajectory is not None:
            self._follow()
        applied = self._sim.applied()
        if applied is not self._announced or self._values is not self._announced_values:
            self._announce(applied)
        try:
            ticks = self._sim.advance(applied=applied)
        except DivergenceError as exc:
            return self._halt(str(exc))
        except IntegrationError as exc:
            return self._fail(f'integration failed: {exc}')
        except ArithmeticError as exc:  # the compiled core on a state gone wrong
            return self._halt(f'{type(exc).__name__}: {exc}')
        time_ns = self._sim.time_ns
        row = ticks.rows[0]
        if ticks.first_not_finite >= 0:
            return self._fail(f'non-finite output at t = {time_ns * 1e-9:.9g} s, not published')
        self._error = ''
        self._stopped = False
        self._row = row
        self._last, self._last_time = None, time_ns
        self._ticks += 1
        self._publish(time_ns, row, start)
        took = self._now() - start
        self._tick_ns_sum += took
        self._tick_ns_max = max(self._tick_ns_max, took)
        self._ticks_in_report += 1
        return True

    def _announce(self, applied: Applied) -> None:
        """Publish on ~/applied/* what the tick about to run takes, where it changed."""
        t = self._sim.time_ns
        if self._announced_values is not self._values:
            before = self._announced_values
            changed = {
                n: (config.SPECS[n].kind, v) for n, v in self._values.items()
                if n in config.SPECS and (before is None or before.get(n) != v)
                and not (before is None and config.SPECS[n].unrecorded(v))
            }
            if changed or before is None:
                event = interface.parameter_event(t, self.get_fully_qualified_name(), changed, first=before is None)
                self._applied_publishers['parameters'].publish(interface.serialize(event))
            self._announced_values = self._values
        previous = self._announced
        if applied.same_as(previous):
            self._announced = applied
            return
        joints, wind_msg = interface.applied_messages(applied, t, frame_id=self._frame_id)
        if not applied.same_commands(previous):
            self._applied_publishers['joint_commands'].publish(interface.serialize(joints))
        if not applied.same_wind(previous):
            self._applied_publishers['wind'].publish(interface.serialize(wind_msg))
        if not applied.same_base(previous if previous is not None else _STILL):  # none while the base stands still
            base = interface.applied_base_message(applied, t, frame_id=self._frame_id)
            self._applied_publishers['base'].publish(interface.serialize(base))
        self._announced = applied

    def _halt(self, cause: str) -> bool:
        self._diverged = f'diverged: {cause}; ~/reset to recover'
        return self._fail(self._diverged)

    def _fail(self, text: str) -> bool:
        self._failed += 1
        self._error = text
        self._log('integrator', text)
        return False

    def _publish(self, time_ns: int, row: np.ndarray, now: int) -> None:
        # Only outputs someone takes are packed. Who takes what is looked up again every
        # LISTENERS_S of steady time in real time (a new subscriber waits that long at most for
        # its first message), at every tick in lockstep.
        if self._lockstep or now - self._listened_at >= LISTENERS_S * 1e9:
            self._listen(now)
        if self._listened or self._packer_tf:
            for publisher, message in zip(self._listened, self._packer.pack(time_ns, row)):
                publisher.publish_raw(message)
        if self._markers_publisher is not None and self._markers_period is not None:
            if markers.due(time_ns, self._markers_last, self._markers_period):
                self._markers_last = time_ns
                snap = self._last_snapshot()
                if snap is not None and self._markers_publisher.get_subscription_count():
                    level = self._assessment()
                    array = markers.marker_array(snap, self._markers, level=None if level is None else int(level.level))
                    self._markers_publisher.publish(interface.serialize(array))
        if self._tf is not None:
            self._tf.publish(time_ns, self._packer.messages[-1] if self._packer_tf else None)
        if self._clock_publisher is not None:
            self._clock_publisher.handle.publish_raw(self._clock_packer.pack(time_ns))

    def _listen(self, now: int) -> None:
        """Look up which outputs have subscribers; pack those from now on."""
        keys = [k for k, p in self._publishers_by_key.items() if p.get_subscription_count()]
        if self._tf is not None:
            self._tf.listen()
        tf_listened = self._tf is not None and self._tf.listened
        if keys != self._packer_keys or tf_listened != self._packer_tf:
            # /tf last, when someone takes it (its rate is the broadcaster's business).
            more = [self._tf.row_layout()] if self._tf is not None and tf_listened else []
            self._packer = self._encoder.row_packer(keys, *more)
            self._packer_keys = keys
            self._packer_tf = tf_listened
            # rclpy's publisher handles take the packer's bytearrays as they are (Publisher.publish
            # takes bytes only; its handle copies what it is given, and the publishers live as long
            # as the node, whose destroy_node() stops the loop first).
            self._listened = [self._publishers_by_key[k].handle for k in keys]
        self._listened_at = now

    def _assessment(self) -> safety.Assessment | None:
        """Return the 3-second gust at the boom tip against the limits, None before any wind."""
        gust = self._tip_gust.value(self._sim.time_ns)
        if gust is None or all(self._winds.vector(i) is None for i in range(len(self._winds))):
            return None
        return safety.assess(gust, self._lift)

    def _run_due(self, now: int) -> int | None:
        """Run the ticks due at steady time now (the loop's thread); return when to come back, ns."""
        with self._lock:
            self._apply_pending()  # a new real_time_factor sets the schedule before it is read
            if self._paused:
                self._schedule.restart()
                return now + round(IDLE_S * 1e9)
            if self._rtf == 0.0:
                deadline = now + round(BATCH_S * 1e9)
                while self._tick():
                    if self._paused or self._rtf != 0.0 or self._now() >= deadline:
                        return self._now() + round(YIELD_S * 1e9)
                # a failed tick: try again a tick later, not in a busy loop
                return self._now() + self._sim.params.integrator.dt_ns
            due = self._schedule.take(now)
        for _ in range(due):
            with self._lock:
                rtf = self._rtf
                if self._paused or not self._tick() or self._rtf != rtf:
                    break  # paused, failed, or retimed by a parameter change
        with self._lock:
            nxt = self._schedule.due_ns
        return None if nxt is None else math.ceil(nxt)

    def _on_loop_error(self, exc: Exception) -> bool:
        """A fault in the loop outside the core's own errors: report it; go on while ROS runs."""
        if not self.context.ok():
            return False
        with self._lock:
            self._fail(f'internal error in the loop: {type(exc).__name__}: {exc}')
        if self._throttle.ready('loop:traceback', self._now()) is not None:  # at most once a second
            self.get_logger().error(''.join(traceback.format_exception(exc)).rstrip())
        return True

    # Services ----------------------------------------------------------------------------

    def _on_step(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            return self._step(response)

    def _step(self, response: Trigger.Response) -> Trigger.Response:
        if not self._lockstep:
            response.success = False
            response.message = 'not in lockstep mode (parameter lockstep is false)'
            return response
        if self._paused:
            response.success = False
            response.message = f'paused at t = {self._sim.time_ns * 1e-9:.9f} s'
            return response
        ok = True
        for _ in range(self._values['steps_per_call']):
            ok = self._tick()
            if not ok:
                break
        response.success = ok
        response.message = f't = {self._sim.time_ns * 1e-9:.9f} s' if ok else self._error
        return response

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            return self._reset(response)

    def _reset(self, response: Trigger.Response) -> Trigger.Response:
        self._apply_pending()
        self._sim.reset()
        with self._inbox:
            self._queue.clear()
        self._winds.reset()
        self._tip_gust.reset()
        self._tip_speed = None
        self._markers_last = None
        self._announced = self._announced_values = None
        # A new run from t = 0: a recorder that joins later must not get the old run's history.
        for publisher in self._applied_publishers.values():
            self.destroy_publisher(publisher)
        self._applied_publishers = self._create_applied_publishers()
        if self._tf is not None:
            self._tf.reset()
        self._error = ''
        self._diverged = ''
        self._last, self._last_time = self._good(self._sim.snapshot()), None
        self._report_sim = 0
        response.success = True
        response.message = 'reset to t = 0 (inputs received before the reset were discarded)'
        return response

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        with self._lock:
            self._paused = bool(request.data)
            self._stopped = self._stopped and self._paused
            self._schedule.restart()
            state = 'paused' if self._paused else 'running'
            response.message = f'{state} at t = {self._sim.time_ns * 1e-9:.9f} s'
        if self._loop is not None:
            self._loop.wake()
        response.success = True
        return response

    # The simulator standard (sim_interfaces.py) ------------------------------------------

    @property
    def frame_id(self) -> str:
        """Return the world frame."""
        return self._frame_id

    def play_state(self) -> str:
        """Return 'stopped' (paused since a reset), 'paused' (or lockstep) or 'playing'."""
        with self._lock:
            if self._stopped:
                return 'stopped'
            return 'paused' if self._paused or self._lockstep else 'playing'

    def set_play_state(self, state: str) -> str | None:
        """Play, pause or stop (reset, then pause); return why not, None when done."""
        if state == 'playing' and self._lockstep:
            return 'lockstep: the node advances only when stepped (parameter lockstep is read-only)'
        with self._lock:
            if state == 'stopped':
                self._reset(Trigger.Response())
            self._paused = state != 'playing'
            self._stopped = state == 'stopped'
            self._schedule.restart()
        if self._loop is not None:
            self._loop.wake()
        return None

    def step_paused(self, n: int) -> str | None:
        """Run n ticks of a paused simulation (or one in lockstep), published; return why not, None when done."""
        with self._lock:
            if not (self._paused or self._lockstep or self._stopped):
                return f'the simulation is playing (t = {self._sim.time_ns * 1e-9:.9f} s): pause it first'
            for done in range(n):
                if not self._tick():
                    return f'tick {done + 1} of {n}: {self._error or "failed"}'
        return None

    def reset_run(self) -> None:
        """Back to t = 0, as ~/reset; playing or paused as before."""
        with self._lock:
            self._reset(Trigger.Response())

    def entity_snapshot(self) -> Snapshot | None:
        """Return the snapshot of the last good tick (the start's before any), None if none is good."""
        with self._lock:
            return self._last_snapshot()

    # Diagnostics -------------------------------------------------------------------------

    def _mode(self) -> str:
        if self._paused:
            return 'paused'
        if self._lockstep:
            return 'lockstep'
        return 'as fast as possible' if self._rtf == 0.0 else 'real time'

    def diagnostic_statuses(self, *, mark: bool = True) -> list[diagnostics.Status]:
        """Return the node's statuses now; mark=True starts a new report period."""
        with self._lock:
            return self._statuses(mark)

    def _statuses(self, mark: bool) -> list[diagnostics.Status]:
        now = self._now()
        last = self._last_snapshot()
        sim_now = self._sim.time_ns
        elapsed = now - self._report_steady
        n = self._ticks_in_report
        timed = not self._lockstep and self._rtf > 0.0
        period_error = self._schedule.period_error() if timed else None
        lateness = self._schedule.lateness_percentiles() if timed else None
        waits = list(self._input_waits)
        input_wait = percentiles(waits) if timed and waits else None
        integrator = diagnostics.IntegratorReport(
            mode=self._mode(),
            requested_rtf=self._rtf,
            achieved_rtf=(sim_now - self._report_sim) / elapsed if elapsed > 0 else None,
            ticks=self._ticks,
            sim_time=sim_now * 1e-9,
            overruns=self._schedule.overruns,
            recent_overruns=self._schedule.overruns - self._overruns_mark,
            tick_time_mean=self._tick_ns_sum / n * 1e-9 if n else None,
            tick_time_max=self._tick_ns_max * 1e-9 if n else None,
            period_error_p50=None if period_error is None else period_error[0] * 1e-9,
            period_error_p99=None if period_error is None else period_error[1] * 1e-9,
            lateness_p50=None if lateness is None else lateness[0] * 1e-9,
            lateness_p99=None if lateness is None else lateness[1] * 1e-9,
            late_ticks=self._schedule.late,
            input_wait_p50=None if input_wait is None else input_wait[0] * 1e-9,
            input_wait_p99=None if input_wait is None else input_wait[1] * 1e-9,
            evaluations=self._sim.last_tick.evaluations,
            rejected=self._sim.last_tick.rejected,
            constraint_error=None if last is None else last.constraint_error,
            failed_ticks=self._failed,
            error=self._error,
        )
        timeout = self._sim.params.inputs.wind_timeout
        counts = self.counts()
        winds = [self._wind_report(0, 'wind', (counts['wind_speed'], counts['wind_velocity']), None, sim_now)]
        for i, a in enumerate(self._anemometers):
            winds.append(self._wind_report(i + 1, a.topic, (counts[f'anemometer:{i}'],), a.height, sim_now))
        status = self._sim.input_status()
        commands = diagnostics.CommandReport(
            (counts['joint_commands'], counts['commands']), status.command_modes, status.command_stale
        )
        heard = [self._winds.vector(i) is not None for i in range(len(self._winds))]
        fresh = any(h and not self._winds.stale(i, sim_now, timeout) for i, h in enumerate(heard))
        out = diagnostics.statuses(
            self.get_name(),
            integrator=integrator,
            winds=winds,
            commands=commands,
            snapshot=last,
            assessment=self._assessment(),
            wind_fresh=fresh,
            lift=self._lift,
            stability=self._stability_report(),
            outriggers=bool(self._values.get('stability.enabled', False)),
        )
        if mark:
            for c in self._counters.values():
                with self._inbox:
                    c.mark()
            self._overruns_mark = self._schedule.overruns
            self._report_steady = now
            self._report_sim = sim_now
            self._tick_ns_sum = self._tick_ns_max = self._ticks_in_report = 0
        return out

    def _stability_report(self) -> diagnostics.StabilityReport | None:
        """Return the outriggers of the last good tick (None before one, or with stability off)."""
        if not self._values.get('stability.enabled', False) or not self._ticks:
            return None
        rec = records(self._row)
        return diagnostics.StabilityReport(
            tuple(rec['outrigger_reactions'].tolist()), float(rec['tipping_margin']),
            self._values['stability.margin_limit'], self._values['stability.warn_fraction'])

    def _wind_report(
        self, source: int, name: str, counts: tuple[Counts, ...], height: float | None, now: int
    ) -> diagnostics.WindReport:
        vector = self._winds.vector(source)
        return diagnostics.WindReport(
            name=name,
            counts=counts,
            height=height,
            age=self._winds.age(source, now),
            stale=self._winds.stale(source, now, self._sim.params.inputs.wind_timeout),
            speed=None if vector is None else wind.horizontal_speed(vector),
            optional=source == 0 and self._fusion,
        )

    def _on_diagnostics(self) -> None:
        with self._lock:
            statuses, time_ns = self.diagnostic_statuses(), self._sim.time_ns
        array = convert.diagnostic_array(statuses, time_ns=time_ns, hardware_id=self.get_fully_qualified_name())
        self._diagnostics_publisher.publish(array)

