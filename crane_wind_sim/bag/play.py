"""Play a bag's topics with their recorded timing and QoS: what ``crane-wind-sim play`` runs.

Checked first:
    The whole bag is read once before anything is published (types known, a topic of the
    simulator's interface, or ``/clock`` or ``/diagnostics``, with its interface type, log times
    in order, every message deserializable), so a bad bag never half-plays.

Timing:
    Message ``i`` goes out when the wall (steady) clock has advanced ``(t_i - t_0) / rate``
    since playback started, ``t`` the log times and ``t_0`` the first one played (after
    ``start_offset_s``). The raw CDR bytes are published unchanged.

QoS:
    Each topic's publisher offers its recorded QoS as ``ros2 bag play`` adapts it: reliability
    and durability of the recorded publishers when they agree (reliable and volatile when they
    do not: that reaches every subscriber), history and depth when recorded (discovery records
    them as ``unknown``: keep-last 10 then). Deadline, lifespan and liveliness are left at the
    defaults.

Clock:
    ``clock_hz`` publishes ``/clock`` (best effort, depth 1) at that rate on the wall clock with
    the playback position in bag time (frozen while paused), for nodes with ``use_sim_time``.

Pausing:
    The player node (``crane_wind_sim_player``) serves ``~/pause``, ``~/resume`` and
    ``~/toggle_paused`` (std_srvs/Trigger). ``start_paused`` waits for ``~/resume`` (or Enter,
    when stdin is a terminal: each line toggles), so a test or a launch file can resume once its
    subscribers are matched; a CI run has no stdin and uses the service.

Matching:
    The player logs a line ``/wind/velocity: matched by 2 subscriptions`` whenever the number of
    subscriptions a played topic's publisher is matched with changes (its own DDS view, which can
    trail the ROS graph). Resume after that line and the first messages reach every subscriber.
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_full_topic_name import validate_full_topic_name
from rclpy.validate_node_name import validate_node_name
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from .. import stamps
from ..core.checks import NumberError, number
from ..errors import BagError, one_line
from ..messages.interface import OUTPUTS, input_topics, resolve
from .reader import bag_info, read_messages, read_raw
from .runtime import install_stop_signals, log_line, message_class, restore_signals

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator, Sequence

    from rosbags.interfaces import Qos

DEFAULT_CLOCK_HZ = 40.0
"""``--clock`` without a rate publishes at this rate (as ``ros2 bag play --clock``)."""
DEFAULT_DEPTH = 10
NODE_NAME = 'crane_wind_sim_player'
CLOCK_TOPIC = '/clock'
MATCHES_PERIOD_NS = 50_000_000
"""How often the player looks at its publishers' matched subscriptions (report_matches), ns."""


class PlayOptions(NamedTuple):
    """What to play and how."""

    bag: Path
    rate: float = 1.0
    loop: bool = False
    topics: tuple[str, ...] = ()
    """Play only these topics (absolute names in the bag); empty: all."""
    remap: tuple[tuple[str, str], ...] = ()
    """(bag topic, published topic) pairs."""
    clock_hz: float | None = None
    """Publish /clock at this rate; None: no clock."""
    start_paused: bool = False
    start_offset_s: float = 0.0
    """Skip this much of the bag's start, s of bag time."""
    playback_duration_s: float | None = None
    """Play at most this much bag time, s; None: to the end."""
    delay_s: float = 0.0
    """Wall time to wait before playing, s (after publishers are created)."""
    node_name: str = NODE_NAME
    wait_acked_s: float = 2.0
    """At the end, wait at most this long for reliable subscribers to acknowledge, s."""


class PlaySummary(NamedTuple):
    """What a playback published."""

    counts: dict[str, int]
    """Messages per published topic."""
    loops: int
    """Complete passes over the bag."""


class _Topic(NamedTuple):
    name: str
    """In the bag."""
    published: str
    msgtype: str
    qos: QoSProfile


def parse_remap(text: str) -> tuple[str, str]:
    """Parse ``FROM:=TO`` into absolute topic names.

    Raises:
        BagError: Not of that form, or a name is invalid.

    """
    old, sep, new = text.partition(':=')
    if not sep or not old or not new:
        msg = f'remap {text!r} is not of the form FROM:=TO'
        raise BagError(msg)
    names = tuple(x if x.startswith('/') else f'/{x}' for x in (old, new))
    for name in names:
        _check_name(name)
    return names[0], names[1]


def _check_name(name: str) -> None:
    try:
        validate_full_topic_name(name)
    except Exception as err:  # noqa: BLE001 - rclpy raises its own exception types
        msg = f'invalid topic {name!r}: {one_line(err)}'
        raise BagError(msg) from None


def known_types() -> dict[str, str]:
    """Return topic -> type of the simulator's interface (root namespace), /clock, /diagnostics."""
    known = dict(input_topics())
    known.update({resolve(t.name): t.msgtype for t in OUTPUTS.values()})
    known[CLOCK_TOPIC] = 'rosgraph_msgs/msg/Clock'
    known['/diagnostics'] = 'diagnostic_msgs/msg/DiagnosticArray'
    return known


def publisher_qos(profiles: Sequence[Qos]) -> QoSProfile:
    """Return the QoS to republish with, from a topic's recorded offered profiles."""
    if not profiles:
        return QoSProfile(depth=DEFAULT_DEPTH)
    reliabilities = {p.reliability for p in profiles}
    durabilities = {p.durability for p in profiles}
    reliability = ReliabilityPolicy.RELIABLE
    if reliabilities == {QosReliability.BEST_EFFORT}:
        reliability = ReliabilityPolicy.BEST_EFFORT
    elif reliabilities == {QosReliability.SYSTEM_DEFAULT}:
        reliability = ReliabilityPolicy.SYSTEM_DEFAULT
    durability = DurabilityPolicy.VOLATILE
    if durabilities == {QosDurability.TRANSIENT_LOCAL}:
        durability = DurabilityPolicy.TRANSIENT_LOCAL
    first = profiles[0]
    if first.history == QosHistory.KEEP_ALL:
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=reliability,
                          durability=durability)
    depth = first.depth if first.history == QosHistory.KEEP_LAST and first.depth > 0 else DEFAULT_DEPTH
    return QoSProfile(depth=depth, reliability=reliability, durability=durability)


class _Plan(NamedTuple):
    topics: dict[str, _Topic]
    start_ns: int
    end_ns: int | None
    count: int  # type: ignore[assignment]  # a field named as tuple.count, as rosbags names it


def plan(options: PlayOptions, *, log: Callable[[str], None] = lambda _: None) -> _Plan:
    """Check the bag and the options; return what will be published.

    Raises:
        BagError: A bad bag (unreadable, incomplete, unknown type, interface topic of another
            type, out-of-order times, undeserializable message, nothing to play) or bad options.

    """
    bag = options.bag
    try:
        number('rate', options.rate, low=0.0, high=1.0e6, low_open=True, smallest=1e-3)
        if options.clock_hz is not None:
            number('clock rate', options.clock_hz, low=0.0, high=1.0e4, low_open=True, smallest=1e-3,
                   unit=' Hz')
        number('start offset', options.start_offset_s, low=0.0, high=1.0e9, unit=' s')
        if options.playback_duration_s is not None:
            number('playback duration', options.playback_duration_s, low=0.0, high=1.0e9, low_open=True,
                   smallest=1e-3, unit=' s')
        number('delay', options.delay_s, low=0.0, high=1.0e6, unit=' s')
    except NumberError as exc:
        raise BagError(str(exc)) from None
    try:
        validate_node_name(options.node_name)
    except Exception as err:  # noqa: BLE001 - rclpy raises its own exception types
        msg = f'invalid node name {options.node_name!r}: {one_line(err)}'
        raise BagError(msg) from None
    info = bag_info(bag)
    present = {t.topic: t for t in info.topics}
    for topic in options.topics:
        if topic not in present:
            msg = f'{bag}: no topic {topic!r} in the bag (it has {sorted(present)})'
            raise BagError(msg)
    remap = dict(options.remap)
    known = known_types()
    selected: dict[str, _Topic] = {}
    for t in info.topics:
        if options.topics and t.topic not in options.topics:
            continue
        published = remap.get(t.topic, t.topic)
        if options.clock_hz is not None and published == CLOCK_TOPIC:
            log(f'warning: {bag}: not playing its {t.topic} (--clock publishes {CLOCK_TOPIC})')
            continue
        expected = known.get(published, t.msgtype)
        if t.msgtype != expected:
            msg = f'{bag}: topic {t.topic!r} has type {t.msgtype!r}, expected {expected!r}'
            raise BagError(msg)
        selected[t.topic] = _Topic(t.topic, published, t.msgtype, publisher_qos(t.qos))
    types = {s.name: s.msgtype for s in selected.values()}
    first: int | None = None
    count = 0
    for m in read_messages(bag, topics=types) if types else ():
        first = m.time_ns if first is None else first
        count += 1
    if first is None:
        msg = f'{bag}: no messages to play'
        raise BagError(msg)
    for chosen in selected.values():
        try:
            message_class(chosen.msgtype)
        except BagError as err:
            msg = f'{bag}: topic {chosen.name!r}: {err}'
            raise BagError(msg) from None
    start = first + stamps.from_seconds(options.start_offset_s)
    end = None if options.playback_duration_s is None else start + stamps.from_seconds(options.playback_duration_s)
    return _Plan(selected, start, end, count)


class Timeline:
    """Map bag time to steady wall time at a rate, with pauses."""

    def __init__(self, bag_ns: int, *, rate: float, paused: bool, now_ns: int) -> None:
        """Start at bag time bag_ns at wall time now_ns, paused or not."""
        self.rate = rate
        self._bag = bag_ns
        self._wall = now_ns
        self.paused = paused

    def position(self, now_ns: int) -> int:
        """Return the bag time playing at wall time now_ns (frozen while paused)."""
        if self.paused:
            return self._bag
        return self._bag + round((now_ns - self._wall) * self.rate)

    def due(self, bag_ns: int) -> int:
        """Return the wall time at which bag time bag_ns plays (not meaningful while paused)."""
        return self._wall + round((bag_ns - self._bag) / self.rate)

    def pause(self, now_ns: int) -> None:
        """Freeze the position."""
        if not self.paused:
            self._bag, self._wall, self.paused = self.position(now_ns), now_ns, True

    def resume(self, now_ns: int) -> None:
        """Go on from the frozen position."""
        if self.paused:
            self._wall, self.paused = now_ns, False

    def restart(self, bag_ns: int, now_ns: int) -> None:
        """Jump to bag time bag_ns now (the next loop)."""
        self._bag, self._wall = bag_ns, now_ns


class Player(Node):
    """Publishers of the played topics, /clock, and the pause services."""

    def __init__(
        self,
        topics: dict[str, _Topic],
        *,
        timeline: Timeline,
        clock: bool,
        name: str = NODE_NAME,
        log: Callable[[str], None] = lambda _: None,
        context: Context | None = None,
    ) -> None:
        """Create the publishers and services."""
        super().__init__(name, context=context, start_parameter_services=False)
        self.timeline = timeline
        self._log = log
        self.publishers_by_topic = {
            t.name: self.create_publisher(message_class(t.msgtype), t.published, t.qos)
            for t in topics.values()
        }
        self.clock_publisher = (
            self.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            )
            if clock
            else None
        )
        self.create_service(Trigger, '~/pause', self._on_pause)
        self.create_service(Trigger, '~/resume', self._on_resume)
        self.create_service(Trigger, '~/toggle_paused', self._on_toggle)
        self._matched = dict.fromkeys(self.publishers_by_topic, 0)

    def report_matches(self) -> None:
        """Log each played topic (as published) whose number of matched subscriptions changed since the last call.

        "matched" is the writer's own view (DDS): a subscription the ROS graph already lists may not
        be matched yet, and best-effort messages published before that do not reach it. A test or a
        launch file that must not lose the first messages resumes after the line it waits for.
        """
        for topic, publisher in self.publishers_by_topic.items():
            count = publisher.get_subscription_count()
            if count != self._matched[topic]:
                self._matched[topic] = count
                self._log(f'{publisher.topic_name}: matched by {count} subscription{"" if count == 1 else "s"}')

    def toggle(self) -> None:
        """Pause if playing, resume if paused."""
        now = time.monotonic_ns()
        if self.timeline.paused:
            self.timeline.resume(now)
        else:
            self.timeline.pause(now)
        self._log('paused' if self.timeline.paused else 'playing')

    def _answer(self, response: Trigger.Response, changed: bool) -> Trigger.Response:
        response.success = changed
        response.message = 'paused' if self.timeline.paused else 'playing'
        if changed:
            self._log(response.message)
        return response

    def _on_pause(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        changed = not self.timeline.paused
        self.timeline.pause(time.monotonic_ns())
        return self._answer(response, changed)

    def _on_resume(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        changed = self.timeline.paused
        self.timeline.resume(time.monotonic_ns())
        return self._answer(response, changed)

    def _on_toggle(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.toggle()
        return self._answer(response, True)

    def publish_clock(self, bag_ns: int) -> None:
        """Publish /clock at bag time bag_ns."""
        assert self.clock_publisher is not None
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = stamps.split(max(bag_ns, 0))
        self.clock_publisher.publish(msg)


def _stdin_toggles(stop: threading.Event) -> threading.Event:
    """Return an event set whenever a line comes on stdin, if stdin is a terminal."""
    toggled = threading.Event()
    if not sys.stdin or not sys.stdin.isatty():
        return toggled

    def reader() -> None:
        while not stop.is_set() and sys.stdin.readline():
            toggled.set()

    threading.Thread(target=reader, name='play-stdin', daemon=True).start()
    return toggled


def play(
    options: PlayOptions,
    *,
    stop: threading.Event | None = None,
    log: Callable[[str], None] = log_line,
) -> PlaySummary:
    """Play the bag until its end (or forever with loop), SIGINT, SIGTERM or ``stop``.

    Args:
        options: What to play and how.
        stop: Set it to stop (for callers in other threads); signals are handled only when
            called from the main thread.
        log: Where progress lines go.

    Returns:
        What was published.

    Raises:
        BagError: A bad bag or bad options (see :func:`plan`); nothing is published then.

    """
    checked = plan(options, log=log)
    stop = stop or threading.Event()
    previous = install_stop_signals(stop)
    context = Context()
    node: Player | None = None
    counts = {t.published: 0 for t in checked.topics.values()}
    loops = 0
    try:
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        timeline = Timeline(
            checked.start_ns, rate=options.rate, paused=options.start_paused,
            now_ns=time.monotonic_ns(),
        )
        node = Player(
            checked.topics, timeline=timeline, clock=options.clock_hz is not None,
            name=options.node_name, log=log, context=context,
        )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        toggled = _stdin_toggles(stop)
        clock_period = None if options.clock_hz is None else round(stamps.NS_PER_S / options.clock_hz)
        next_clock = time.monotonic_ns()

        next_matches = 0

        def wait_until(deadline: int | None) -> None:
            """Serve services and /clock until the deadline (None: until resumed)."""
            nonlocal next_clock, next_matches
            while not stop.is_set():
                if time.monotonic_ns() >= next_matches:  # at most every 50 ms
                    node.report_matches()
                    next_matches = time.monotonic_ns() + MATCHES_PERIOD_NS
                if toggled.is_set():
                    toggled.clear()
                    node.toggle()
                now = time.monotonic_ns()
                if clock_period is not None and now >= next_clock:
                    node.publish_clock(timeline.position(now))
                    next_clock = max(next_clock + clock_period, now - clock_period)
                target = None if timeline.paused else deadline
                if target is not None and now >= target:
                    return
                wake = [now + 100_000_000]
                if target is not None:
                    wake.append(target)
                if clock_period is not None:
                    wake.append(next_clock)
                executor.spin_once(timeout_sec=max(0.0, (min(wake) - now) * 1e-9))

        log(
            f'playing {options.bag}: {checked.count} messages on {len(checked.topics)} topics'
            f' at rate {options.rate:g}' + (' (paused: call ~/resume)' if options.start_paused else '')
        )
        if options.delay_s > 0.0:
            end = time.monotonic() + options.delay_s
            while not stop.is_set() and (left := end - time.monotonic()) > 0.0:
                executor.spin_once(timeout_sec=min(left, 0.1))
            timeline.restart(checked.start_ns, time.monotonic_ns())
        types = {t.name: t.msgtype for t in checked.topics.values()}
        while not stop.is_set():
            for m in _window(read_raw(options.bag, topics=types), checked):
                wait_until(timeline.due(m.time_ns))
                if stop.is_set():
                    break
                topic = checked.topics[m.topic]
                node.publishers_by_topic[m.topic].publish(m.data)
                counts[topic.published] += 1
            else:
                loops += 1
                if not options.loop:
                    break
                timeline.restart(checked.start_ns, time.monotonic_ns())
                continue
            break
        _wait_acked(node, options.wait_acked_s)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        restore_signals(previous)
    log(f'played {sum(counts.values())} messages on {len(counts)} topics')
    return PlaySummary(counts, loops)


def _window(messages: Iterator[Any], checked: _Plan) -> Iterator[Any]:
    """Yield the messages from the start offset to the end of the playback duration."""
    for m in messages:
        if m.time_ns < checked.start_ns:
            continue
        if checked.end_ns is not None and m.time_ns > checked.end_ns:
            return
        yield m


def _wait_acked(node: Player, timeout_s: float) -> None:
    """Give reliable subscribers time to acknowledge the last messages before exiting."""
    deadline = time.monotonic() + timeout_s
    for publisher in node.publishers_by_topic.values():
        remaining = deadline - time.monotonic()
        if remaining <= 0.0:
            return
        if publisher.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
            publisher.wait_for_all_acked(Duration(nanoseconds=stamps.from_seconds(remaining)))
