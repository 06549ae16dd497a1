"""The simulator under test: its options, and CraneSim, the handle a test drives it with."""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .. import config, stamps
from ..messages import interface
from ..resources import share_path
from ..ros.launch import Launched, isolated_domain
from .messages import Received, bag_inputs, joint_command, stamp_ns, wind_speed, wind_velocity
from .probe import QUEUE_DEPTH, Probe
from .recording import RECORD_MARK_TOPIC, RECORDER_NODE, Recording
from .waiting import KitError

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile

# rclpy is imported inside the functions: loading this plugin must not need a ROS install.

DEFAULT_PARAMS = share_path('msg_config', 'paper_crane.yaml')
DEFAULT_OUTPUTS = ('pose', 'joint_states', 'boom_tip', 'tension')
"""Output topics (interface.OUTPUTS keys) the kit subscribes to unless told otherwise."""
JOINT_STATE = 'sensor_msgs/msg/JointState'
# QUEUE_DEPTH (the probe's) is also the depth of the node's output publishers in lockstep: a step
# of up to this many ticks loses nothing, however slow a subscriber (a recorder).


# Options -----------------------------------------------------------------------------------


class SimOptions(NamedTuple):
    """How to run the simulator for a test."""

    params: Mapping[str, Any] = {}
    """Parameter overrides (name -> value, ROS types: 1200.0 for a double) over param_file."""
    param_file: Path | None = None
    """A ROS 2 parameter file; None: msg_config/paper_crane.yaml (the paper's crane)."""
    lockstep: bool = True
    """True: ~/step drives the node; False: it runs on its timer at real_time_factor (sim time)."""
    steps_per_call: int = 1
    """Ticks per ~/step call (lockstep)."""
    real_time_factor: float = 1.0
    """Without lockstep: 1 = real time, 0 = as fast as possible."""
    process: bool = False
    """Run the node as a subprocess (the crane_sim executable) instead of in the test's process."""
    executable: tuple[str, ...] = ()
    """The command that starts the node (before --ros-args); default: $CRANE_SIM_EXECUTABLE,
    else ``python -m crane_wind_sim.ros.executable``."""
    outputs: tuple[str, ...] = DEFAULT_OUTPUTS
    """Output topics to subscribe to (interface.OUTPUTS keys)."""
    reliable_wind: bool | None = None
    """Make the node's wind subscriptions reliable (nothing lost); default: in lockstep only.
    A reliable subscription does not hear best-effort publishers such as ``play`` of an
    anemometer bag."""
    startup_timeout: float = 60.0
    """s of wall time for the node to come up (the first start may compile the core)."""
    timeout: float = 20.0
    """Default wall-time deadline of each wait, s."""


def _ros_value(value: Any) -> str:
    """Return a parameter value as ``-p name:=value`` takes it (YAML)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_ros_value(v) for v in value) + ']'
    return str(value)


def node_command() -> list[str]:
    """Return the command that starts the simulator's executable (before its --ros-args)."""
    exe = os.environ.get('CRANE_SIM_EXECUTABLE')
    return [exe] if exe else [sys.executable, '-m', 'crane_wind_sim.ros.executable']


class CraneSim(Probe):
    """The simulator running for a test, and the probe that talks to it (see the package doc).

    A Probe (crane_wind_sim.testing.probe) whose spin also publishes the fed inputs that are due
    (sim time) and checks the simulator's process, whose publishers wait for every subscription
    the graph shows (and a recorder's), and which knows the simulator's services and outputs.
    """

    def __init__(self, options: SimOptions = SimOptions(), *, domain_id: int | None = None,
                 log_dir: Path | None = None) -> None:
        """Start the simulator and the probe; wait until they are connected.

        Args:
            options: How to run it.
            domain_id: ROS domain (default: ROS_DOMAIN_ID, else 0); see isolated_domain().
            log_dir: Where the logs of started processes go (default: a temporary directory).

        Raises:
            KitError: The node did not start (its output is in the message).
            ParameterError: A bad parameter (in-process).
        """
        self.options = options
        self.domain_id = int(os.environ.get('ROS_DOMAIN_ID', '0')) if domain_id is None else domain_id
        self.values = self._values()
        self.dt_ns = config.to_sim_params(self.values).integrator.dt_ns
        self._tmp = None if log_dir is not None else tempfile.TemporaryDirectory(prefix='crane_sim-')
        self.log_dir = log_dir if log_dir is not None else Path(self._tmp.name)  # type: ignore[union-attr]
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.time_ns = 0
        """The simulator's time as the kit knows it: the last tick's (lockstep) or /clock (sim time)."""
        self.node: Any = None
        """The in-process CraneSimNode, None with process=True."""
        self.process: Launched | None = None
        self.launched: list[Launched] = []
        self._feed: list[tuple[int, str, Any]] = []
        self._fed = 0
        self._matched: set[str] = set()
        self._dirty: dict[str, tuple[str, int]] = {}
        """Input topic -> (INPUTS key, count the in-process node must reach) since the last step."""
        self._sync: list[Received] = []
        self._recordings: list[Recording] = []
        super().__init__(domain_id=self.domain_id, timeout=options.timeout)
        try:
            self._start()
        except BaseException:
            self.close()
            raise

    # Set-up ----------------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Return the simulator's time as the kit knows it, s (see time_ns)."""
        return stamps.to_seconds(self.time_ns)

    @property
    def lockstep(self) -> bool:
        """Tell whether ~/step drives the simulator."""
        return self.options.lockstep

    def _overrides(self) -> dict[str, Any]:
        o = self.options
        extra: dict[str, Any] = {'lockstep': o.lockstep, 'publish_clock': True}
        if o.lockstep:
            extra['steps_per_call'] = int(o.steps_per_call)
            for t in interface.OUTPUTS.values():
                extra[f'qos_overrides.{self.topic(t.name)}.publisher.depth'] = QUEUE_DEPTH
        else:
            extra['real_time_factor'] = float(o.real_time_factor)
        reliable = o.lockstep if o.reliable_wind is None else o.reliable_wind
        if reliable:
            for key in ('wind_speed', 'wind_velocity'):
                extra[f'qos_overrides.{self.topic(interface.INPUTS[key].name)}.subscription.reliability'] = 'reliable'
        return {**extra, **dict(o.params)}

    def _values(self) -> dict[str, Any]:
        path = self.options.param_file or DEFAULT_PARAMS
        values = config.resolve([path])
        for name, value in self._overrides().items():
            if name in config.SPECS:
                values[name] = config.check_value(name, value)
        return values

    def _start(self) -> None:
        from rclpy.parameter import Parameter

        o = self.options
        path = o.param_file or DEFAULT_PARAMS
        overrides = self._overrides()
        if o.process:
            args = list(o.executable) or node_command()
            args += ['--ros-args', '--params-file', str(path)]
            for name, value in overrides.items():
                args += ['-p', f'{name}:={_ros_value(value)}']
            self.process = self.launch(args, name='crane_sim')
        else:
            from ..ros.node import CraneSimNode

            file_values = config.read_param_file(path)
            merged = {**file_values, **overrides}
            self.node = CraneSimNode(
                context=self.context, parameter_overrides=[Parameter(n, value=v) for n, v in merged.items()])
            self.add_node(self.node, own=True)
        # The input publishers first: announced now, they are matched by the time they are used.
        for t in interface.INPUTS.values():
            self.publisher(t.name, t.msgtype, wait=False)
        for key in o.outputs:
            out = interface.OUTPUTS[key]
            self.listen(out.name, out.msgtype, timeout=o.startup_timeout)
        if not o.lockstep:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock

            self.probe.create_subscription(
                Clock, '/clock', self._on_clock, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
            return
        self.client(*self._service('step'), timeout=o.startup_timeout)
        if o.process:
            # The node may send its first outputs before it has matched the kit's subscriptions
            # (DDS matches the two ends one after the other): step at rest until they come.
            self._warm_up(lambda: all(len(self.output(k)) for k in o.outputs), o.startup_timeout, 'the outputs')

    def _warm_up(self, done: Callable[[], bool], timeout: float, what: str) -> None:
        """Step at rest until done(), then reset the simulator to t = 0 and forget what came."""
        from std_srvs.srv import Trigger

        deadline = time.monotonic() + timeout
        while True:
            start = self.time_ns
            response = self._call('step', Trigger.Request())
            if not response.success:
                msg = f'~/step failed at t = {stamps.to_seconds(start):.3f} s: {response.message}'
                raise KitError(msg)
            self.time_ns = start + int(self.options.steps_per_call) * self.dt_ns
            pause = time.monotonic() + 0.05  # once connected, an answer comes within milliseconds
            while time.monotonic() < pause and not done():
                self.spin(0.01)
            if done():
                break
            if time.monotonic() > deadline:
                msg = f'timed out after {timeout:g} s waiting for {what}'
                raise AssertionError(msg)
        self._call('reset', Trigger.Request())
        self.time_ns = 0
        for box in self.received.values():
            box.clear()

    def _on_clock(self, msg: Any) -> None:
        self.time_ns = max(self.time_ns, stamps.stamp_ns(msg.clock))

    # Spinning --------------------------------------------------------------------------------

    def spin(self, timeout: float = 0.01) -> None:
        """Run the callbacks that are ready (wait at most timeout s); publish fed inputs that are due."""
        super().spin(timeout)
        if not self.lockstep:
            self._publish_due(self.time_ns)
        if self.process is not None and not self.process.running:
            self.process.check()

    # Topics ----------------------------------------------------------------------------------

    def output(self, key: str) -> Received:
        """Return the buffer of an output (interface.OUTPUTS key, e.g. 'pose'), subscribing if needed."""
        t = interface.OUTPUTS[key]
        return self.listen(t.name, t.msgtype)

    def matched(self, topic: str, subscribers: int, publishers: int) -> bool:
        """Tell whether the kit's and an in-process simulator's ends on topic have matched the others'.

        wait_matched(topic, subscribers=, publishers=) waits for it: call it after launching a
        controller, before the first step. The graph shows at least that many subscriptions and
        publishers on topic besides the kit's own; the kit's publisher there and, in-process, the
        simulator's own publisher or subscription on topic have matched every one of them (a
        subprocess's cannot be asked: the graph is then the test).
        """
        name = self.topic(topic)
        if not super().matched(name, subscribers, publishers):
            return False
        if self.node is None:
            return True
        for pub in self.node.publishers:
            if pub.topic_name == name and pub.get_subscription_count() < subscribers + (name in self.received):
                return False
        for sub in self.node.subscriptions:
            if sub.topic_name == name and sub.get_publisher_count() < publishers + (name in self.publishers):
                return False
        return True

    def publisher(self, topic: str, msgtype: str, qos: QoSProfile | None = None, *, wait: bool = True,
                  timeout: float | None = None) -> Any:
        """Return the kit's publisher on topic, made once; if wait, matched by its subscribers.

        Matched means: by at least one, by every subscription the graph shows on the topic, and
        by the recorder while one records it. Made early (feed() makes the publishers of what it
        feeds), a publisher is known to the processes started later as soon as they discover the
        kit, so that its first message is not lost to a subscriber that has not matched it yet.
        """
        name = self.topic(topic)
        pub = super().publisher(name, msgtype, qos, wait=False)
        if wait and name not in self._matched:
            recording = any(name in r.topics for r in self._recordings if not r.stopped)
            self.wait_subscribed(name, every=True, node=RECORDER_NODE if recording else None, timeout=timeout)
            self._matched.add(name)
        return pub

    def publish(self, topic: str, msg: Any, qos: QoSProfile | None = None) -> None:
        """Publish a rosbags message now on a topic (reliable); waits until its subscribers match."""
        super().publish(topic, msg, qos)
        name = self.topic(topic)
        key = interface.input_key(name)
        if self.node is not None and key is not None:
            _, target = self._dirty.get(name, (key, self.node.counts()[key].received))
            self._dirty[name] = (key, target + 1)

    def command(self, velocity: Mapping[str, float] | None = None, position: Mapping[str, float] | None = None,
                *, topic: str = 'joint_commands') -> None:
        """Publish a joint command: velocities and/or position targets by joint name."""
        self.publish(topic, joint_command(velocity, position, stamp=self.time_ns))

    def wind(self, speed: float | None = None, *, velocity: tuple[float, float, float] | None = None) -> None:
        """Publish a wind speed (m/s, on wind/speed) or a wind vector (m/s, world, on wind/velocity)."""
        if (speed is None) == (velocity is None):
            msg = 'give a speed or a velocity'
            raise ValueError(msg)
        if speed is not None:
            self.publish('wind/speed', wind_speed(speed))
        else:
            assert velocity is not None
            self.publish('wind/velocity', wind_velocity(*velocity, stamp=self.time_ns))

    def feed(self, items: Iterable[tuple[int, str, Any]]) -> None:
        """Schedule inputs (sim time ns, topic, message): each is published when it is due.

        Lockstep: before the step whose first tick starts at or after its time (with
        steps_per_call > 1, one starting later inside a step waits for the next step). Sim time:
        when /clock reaches its time. A feed of crane_wind_sim.ros.cycle_publisher's
        command_schedule() drives the working cycle; bag_inputs() replays a bag.
        """
        items = list(items)
        for _, topic, msg in items:
            self.publisher(topic, msg.__msgtype__, wait=False)
        self._feed.extend(items)
        self._feed[self._fed:] = sorted(self._feed[self._fed:], key=lambda x: x[0])

    def feed_bag(self, bag: str | Path, **kwargs: Any) -> int:
        """Schedule a bag's input messages (keyword arguments of bag_inputs); return how many."""
        items = bag_inputs(bag, **kwargs)
        self.feed(items)
        return len(items)

    def _publish_due(self, time_ns: int) -> None:
        while self._fed < len(self._feed) and self._feed[self._fed][0] <= time_ns:
            _, topic, msg = self._feed[self._fed]
            self._fed += 1
            self.publish(topic, msg)

    def _settle_inputs(self) -> None:
        """Make sure the simulator has what the kit published since the last step.

        In-process: wait until the node has counted it. A subprocess's node cannot be asked; the
        kit's messages leave before its ~/step request does, and the node's executor takes ready
        messages before ready service requests, so they are applied at the step all the same.
        (Waiting for the acknowledgements of a reliable publisher would be certain, but takes up
        to a DDS heartbeat period across processes.)
        """
        if self.node is not None:
            for name, (key, target) in sorted(self._dirty.items()):
                self.wait_for(lambda k=key, n=target: self.node.counts()[k].received >= n,  # type: ignore[misc]
                              what=f'the simulator to receive {name}')
        self._dirty.clear()

    # Services --------------------------------------------------------------------------------

    def _service(self, service: str) -> tuple[Any, str]:
        """Return the type and the name of a service of the simulator (step, reset, pause)."""
        from std_srvs.srv import SetBool, Trigger

        return SetBool if service == 'pause' else Trigger, f'/{config.NODE_NAME}/{service}'

    def _call(self, service: str, request: Any) -> Any:
        return self.call(*self._service(service), request)

    # Stepping --------------------------------------------------------------------------------

    def sync_with(self, topic: str, msgtype: str = JOINT_STATE) -> Received:
        """Make each lockstep step wait for a controller's answer on topic, stamped at the step's end.

        A controller that answers each step with a stamped message (crane_wind_sim's anti_sway
        does at its rate_hz, which steps_per_call ticks should make up) is then in step with the
        simulator: its answer is in before the next ~/step call. Call wait_for_controllers()
        before the first step. Returns the buffer of the answers.
        """
        box = self.listen(topic, msgtype, wait=False)
        self._sync.append(box)
        return box

    def wait_for_controllers(self, *, timeout: float = 30.0) -> None:
        """Step at rest until every sync_with controller answers, then reset the simulator to t = 0.

        Two processes that have just started can take a few seconds (a discovery announcement
        period) to find each other, although the kit sees both. Until a controller answers a
        step it does not hear the simulator's outputs; once it does, the run is reset (the
        controller sees the time go back) and starts from t = 0 with every connection up. Fed
        inputs are kept for the run; nothing is published while waiting.

        Raises:
            AssertionError: No answer within timeout s of wall time.
        """
        if not self.lockstep:
            msg = 'wait_for_controllers() needs lockstep'
            raise KitError(msg)
        names = ', '.join(b.topic for b in self._sync) or 'nothing (no sync_with)'
        self._warm_up(self._answered, timeout, f'answers on {names}')

    def _answered(self) -> bool:
        return all((b.latest_stamp_ns or -1) >= self.time_ns for b in self._sync)

    def step(self, ticks: int | None = None) -> None:
        """Advance the simulator: lockstep, by ticks (default steps_per_call); see the module doc.

        Raises:
            KitError: Not in lockstep, ticks not a multiple of steps_per_call, or a step failed.
            AssertionError: An answer did not come in time.
        """
        from std_srvs.srv import Trigger

        if not self.lockstep:
            msg = 'step() needs lockstep; use run_for() in sim time'
            raise KitError(msg)
        per_call = int(self.options.steps_per_call)
        ticks = per_call if ticks is None else ticks
        if ticks % per_call:
            msg = f'ticks must be a multiple of steps_per_call ({per_call}), got {ticks}'
            raise KitError(msg)
        for _ in range(ticks // per_call):
            self._publish_due(self.time_ns)
            self._settle_inputs()
            response = self._call('step', Trigger.Request())
            if not response.success:
                msg = f'~/step failed at t = {stamps.to_seconds(self.time_ns):.3f} s: {response.message}'
                raise KitError(msg)
            target = self.time_ns + per_call * self.dt_ns
            boxes = [self.received[self.topic(interface.OUTPUTS[k].name)] for k in self.options.outputs
                     if k != 'effective_area']
            boxes += self._sync
            self.wait_for(lambda b=boxes, t=target: all((x.latest_stamp_ns or -1) >= t for x in b),  # type: ignore[misc]
                          what=f'the outputs and answers of the tick at {stamps.to_seconds(target):.3f} s')
            self.time_ns = target
            for recording in self._recordings:
                if not recording.stopped:
                    recording.keep_pace()

    def run_for(self, seconds: float) -> None:
        """Advance the simulator by seconds of sim time (lockstep: steps; sim time: wait on /clock)."""
        self.run_until(lambda: False, max_s=seconds, fail=False)

    def run_until(self, condition: Callable[[], bool], *, max_s: float, fail: bool = True,
                  timeout: float | None = None) -> float:
        """Advance until condition() holds; return the sim time then (s).

        Args:
            condition: Checked after each step (lockstep) or spin (sim time).
            max_s: Give up after this much sim time, s.
            fail: Raise if the condition never held; else stop at max_s.
            timeout: Wall-time deadline, s (default: 10 x max_s / real_time_factor + options.timeout).

        Raises:
            AssertionError: The condition did not hold within max_s (if fail) or the deadline.
        """
        end = self.time_ns + stamps.from_seconds(max_s)
        rtf = self.options.real_time_factor
        wall = timeout or (self.options.timeout + (10.0 * max_s / rtf if not self.lockstep and rtf > 0 else 0.0))
        deadline = time.monotonic() + wall if (timeout or not self.lockstep) else math.inf
        while not condition():
            if self.time_ns >= end:
                if fail:
                    msg = f'the condition did not hold within {max_s:g} s of sim time'
                    raise AssertionError(msg)
                break
            if time.monotonic() > deadline:
                msg = f'timed out after {wall:g} s of wall time at sim time {stamps.to_seconds(self.time_ns):.3f} s'
                raise AssertionError(msg)
            if self.lockstep:
                self.step()
            else:
                self.spin(0.01)
        return stamps.to_seconds(self.time_ns)

    def reset(self) -> None:
        """Call ~/reset: the simulator starts again from t = 0 (pending fed inputs are dropped)."""
        from std_srvs.srv import Trigger

        self._call('reset', Trigger.Request())
        self.time_ns = 0
        self._fed = len(self._feed)

    def pause(self, paused: bool = True) -> None:
        """Call ~/pause."""
        from std_srvs.srv import SetBool

        self._call('pause', SetBool.Request(data=paused))

    # Reading the outputs -----------------------------------------------------------------------

    def load_position(self) -> np.ndarray:
        """Return the load's centre of mass now (load/pose), m, world frame."""
        p = self.output('pose').latest.pose.position
        return np.array([p.x, p.y, p.z])

    def boom_tip(self) -> np.ndarray:
        """Return the boom tip now (crane/boom_tip), m, world frame."""
        p = self.output('boom_tip').latest.point
        return np.array([p.x, p.y, p.z])

    def joints(self) -> dict[str, tuple[float, float]]:
        """Return joint name -> (position, velocity) now (joint_states)."""
        msg = self.output('joint_states').latest
        return {n: (float(p), float(v)) for n, p, v in zip(msg.name, msg.position, msg.velocity, strict=True)}

    def swing(self) -> np.ndarray:
        """Return the horizontal offset (x, y) of the load's centre of mass from the boom tip now, m."""
        return (self.load_position() - self.boom_tip())[:2]

    def swing_history(self, since_ns: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Return (times s, (n, 2) horizontal offsets m) of the load from the tip, at ticks since since_ns."""
        tips = {stamp_ns(m): m.point for m in self.output('boom_tip').messages}
        rows = []
        for m in self.output('pose').messages:
            t = stamp_ns(m)
            if t >= since_ns and t in tips:
                p, q = m.pose.position, tips[t]
                rows.append((stamps.to_seconds(t), p.x - q.x, p.y - q.y))
        arr = np.array(rows, dtype=float).reshape(-1, 3)
        return arr[:, 0], arr[:, 1:]

    # Processes and recording -------------------------------------------------------------------

    def launch(self, args: Sequence[str], *, name: str | None = None, env: Mapping[str, str] | None = None) -> Launched:
        """Start a process (a controller under test) in the simulator's domain; stopped at close()."""
        name = name or Path(args[0]).name
        base = {'ROS_DOMAIN_ID': str(self.domain_id), 'ROS_AUTOMATIC_DISCOVERY_RANGE':
                os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')}
        proc = Launched(args, name=f'{name}-{len(self.launched)}', log_dir=self.log_dir, env={**base, **(env or {})})
        self.launched.append(proc)
        return proc

    def record(self, path: str | Path, *, topics: Sequence[str] = (), storage: str = 'mcap') -> Recording:
        """Record the run with ``crane-wind-sim record`` (a subprocess) from now; return its handle.

        Records the simulator's inputs and outputs, /clock and /diagnostics, and topics (absolute
        or relative to the node). Waits until it has subscribed to every one that has a publisher
        and has stored the node's parameters (so ``validate`` can re-simulate the bag), and until
        it has written a first message of the kit and of the node (see below). Start it after
        wait_for_controllers(), which resets the simulator (validate takes one run per bag).
        In lockstep the steps wait whenever it falls PACE_LAG messages behind. Stop it with
        Recording.stop() (close() does, too), which waits until it has written all the kit saw.
        """
        from ..bag.keys import PARAMS_KEY
        from ..bag.record import default_topics

        path = Path(path)
        names = default_topics() + [self.topic(t) for t in topics] + [RECORD_MARK_TOPIC]
        args = [sys.executable, '-m', 'crane_wind_sim', 'record', '-o', str(path), '--flush-interval', '0.05',
                '-s', storage, *names]
        proc = self.launch(args, name='record')
        recording = Recording(self, proc, path, names)
        self._recordings.append(recording)
        def ready() -> bool:
            proc.check()
            for topic in names:
                pubs = [p for p in self.probe.get_publishers_info_by_topic(topic) if p.node_name != RECORDER_NODE]
                subs = self.probe.get_subscriptions_info_by_topic(topic)
                if pubs and not any(s.node_name == RECORDER_NODE for s in subs):
                    return False
            try:
                return PARAMS_KEY in (path / 'metadata.yaml').read_text()
            except OSError:
                return False

        timeout = max(self.options.timeout, 30.0)
        self.wait_for(ready, timeout=timeout, what=f'the recorder of {path} to be ready')
        for name in list(self.publishers):  # and matched by the kit's publishers
            if name in names:
                self._matched.discard(name)
                self.publisher(name, '', wait=True)
        # A subscription shows in the graph before its end has matched the publishers, and what
        # is published before that is lost to it: wait until the recorder has written a message
        # of the kit (the handshake topic) and, from a subprocess, of the node (its /diagnostics).
        from ..messages.typestore import jazzy_typestore

        mark = jazzy_typestore().types['std_msgs/msg/String'](data=f'recording {path}')
        handshake = self.publisher(RECORD_MARK_TOPIC, 'std_msgs/msg/String', wait=True)
        needed = [RECORD_MARK_TOPIC] + (['/diagnostics'] if self.node is None else [])
        deadline = time.monotonic() + timeout
        while not all(recording.recorded().get(t, 0) > 0 for t in needed):
            if time.monotonic() > deadline:
                msg = f'timed out after {timeout:g} s waiting for the recorder to write {needed}'
                raise AssertionError(msg)
            handshake.publish(interface.serialize(mark))
            end = time.monotonic() + 0.1
            while time.monotonic() < end:
                self.spin(0.02)
        recording.mark()
        return recording

    # Teardown --------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the recordings, the processes started and the simulator; free the context."""
        if self.closed:
            return
        errors = []
        try:
            for r in self._recordings:
                if not r.stopped:
                    try:
                        r.stop(timeout=5.0)
                    except (AssertionError, KitError) as exc:
                        errors.append(str(exc))
            for proc in reversed(self.launched):
                proc.stop(signal.SIGINT, timeout=10.0)
        finally:
            super().close()
            if self._tmp is not None:
                self._tmp.cleanup()
        if errors:
            raise KitError('; '.join(errors))


@contextlib.contextmanager
def crane_simulator(**options: Any) -> Iterator[CraneSim]:
    """Run a simulator on an isolated domain for a block: ``with crane_simulator(lockstep=True) as sim:``."""
    with isolated_domain() as domain, CraneSim(SimOptions(**options), domain_id=domain) as sim:
        yield sim


