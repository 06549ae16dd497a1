"""Record topics to a rosbag2 bag: what ``crane-wind-sim record`` runs (rclpy, no ros2cli).

What is recorded:
    The selected topics (default: the simulator node's inputs, outputs and applied inputs, the
    optional features' among them, plus ``/clock`` and ``/diagnostics``), each from the moment a
    publisher of it appears in the ROS graph (polled every :data:`DISCOVERY_PERIOD_S`); a topic
    with no publisher is never subscribed, so that its QoS and type can be taken from the
    publishers. Messages are taken as raw CDR and stored
    unchanged. Types come from the graph and must be ROS 2 Jazzy types (rosbags' Jazzy store);
    other topics are reported and skipped.

Metadata:
    rosbag2 metadata version 9, MCAP by default (sqlite3 on request). Each topic's
    ``offered_qos_profiles`` are its publishers' QoS as discovery reports them when the topic is
    subscribed, one profile per publisher (history ``unknown`` and depth 0: DDS does not announce
    them, and ``ros2 bag record`` stores the same). The recorder subscribes reliable only if
    every publisher is reliable, transient-local only if every one is, keep-last
    :data:`SUBSCRIPTION_DEPTH`: what DDS has received waits there while the recorder's writing
    stalls (a slow disk, a starved process), up to 10 s of a 100 Hz topic. A recorder flooded
    beyond its pace for longer drops the oldest, as ``ros2 bag record`` does (its history is
    shallower), and stays near the present rather than falling ever further behind (transient
    local: at least the history the node keeps of its applied inputs, interface.APPLIED_DEPTH).
    The simulator node's parameters are fetched from its parameter services once it appears and stored as a parameter
    file in custom_data (:data:`~crane_wind_sim.bag.keys.PARAMS_KEY`), so ``validate`` can
    re-simulate the bag.

Log time:
    The receive time: the DDS reception timestamp on this machine's system clock (ns since the
    epoch). With ``use_sim_time``, the sim time of the last ``/clock`` message received instead;
    the recorder then waits for the first ``/clock`` (at most ``clock_wait_s``) before it
    subscribes to anything else. Log times never go back on a topic: a message that would (the
    system clock stepped back, or sim time was reset) is logged at its topic's previous time.

Flushing and what a kill loses:
    The bag is written straight to its final path, as ``ros2 bag record`` does. Every
    ``flush_interval_s`` (and whenever :data:`FLUSH_BYTES` have come in since the last flush) the
    storage hands its messages to the operating system and metadata.yaml is rewritten as a snapshot
    marked ``recording``. Ctrl-C (SIGINT) or SIGTERM stops it: it writes what DDS has already
    received for it (a recorder behind a flood has a backlog; at most :data:`STOP_WRITE_S`) and
    closes the bag complete. SIGKILL loses at most the messages received since the last flush, that
    is, at most one flush interval of messages (and the ones still queued in DDS); the bag is then
    refused by every reader with a message naming ``crane-wind-sim record --recover BAG``, which
    rewrites it complete with everything flushed (:mod:`crane_wind_sim.bag.recover`). Flushes do not
    fsync: a power cut may lose what the OS had not yet written back.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import rclpy
import yaml
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters, GetParameterTypes, ListParameters
from rclpy.context import Context
from rclpy.exceptions import InvalidHandle
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_full_topic_name import validate_full_topic_name
from rclpy.validate_node_name import validate_node_name
from rosgraph_msgs.msg import Clock

from .. import config, stamps
from ..core.checks import NumberError, number
from ..errors import BagError, one_line
from ..messages.interface import APPLIED, APPLIED_DEPTH, HOOK_OUTPUTS, INPUTS, OUTPUTS, STABILITY_OUTPUTS, resolve
from ..messages.typestore import jazzy_typestore
from ..package import __version__
from .keys import LOG_TIME_KEY, PARAMS_KEY, SOURCE_KEY
from .runtime import install_stop_signals, log_line, message_class, restore_signals
from .writer import BagWriter

if TYPE_CHECKING:
    from collections.abc import Iterable

    from .writer import Storage

DEFAULT_FLUSH_INTERVAL_S = 1.0
"""Default longest time between flushes, s: the most a killed recorder loses."""
FLUSH_BYTES = 1 << 20
"""A flush also happens when this many bytes came in since the last one."""
DISCOVERY_PERIOD_S = 0.1
"""How often the graph is polled for new publishers, s."""
SUBSCRIPTION_DEPTH = 1000
"""Keep-last depth of the recorder's subscriptions (10 s of a 100 Hz topic)."""
TAKE_BATCH = SUBSCRIPTION_DEPTH
"""Most messages of one topic written per executor wake-up: all its reader history holds."""
BATCH_WAIT_S = 0.01
"""Pause after writing, s: messages gather in the DDS history and are taken in batches (the
recorder's CPU falls to a third at 1000 messages a second; log times are DDS receive times, so
they do not move)."""
STOP_WRITE_S = 5.0
"""Most time a stopping recorder spends writing what DDS has already received for it, s."""
IDLE_SPINS = 20
"""Executor turns in a row without a message that tell a stopping recorder it has all."""
EXTRA_TOPICS = ('/clock', '/diagnostics')
"""Recorded by default besides the node's inputs, outputs and applied inputs, if published."""
NOT_WITH_ALL = ('/rosout', '/parameter_events')
"""Left out of ``all_topics`` recordings (ROS's own logging and parameter traffic)."""
NODE_NAME = 'crane_wind_sim_recorder'


class RecordOptions(NamedTuple):
    """What to record, where and how."""

    out: Path
    topics: tuple[str, ...] = ()
    """Absolute topic names; empty: :func:`default_topics`."""
    all_topics: bool = False
    """Record every published topic (but :data:`NOT_WITH_ALL`)."""
    storage: Storage = 'mcap'
    flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S
    use_sim_time: bool = False
    namespace: str = '/'
    """Namespace of the simulator node."""
    node: str = config.NODE_NAME
    """Name of the simulator node (its parameters and ``~/`` topics)."""
    duration_s: float | None = None
    """Stop after this many seconds (wall time); None: at SIGINT or SIGTERM."""
    overwrite: bool = False
    clock_wait_s: float = 10.0
    """With use_sim_time: how long to wait for the first /clock, s."""


class RecordSummary(NamedTuple):
    """What a recording wrote."""

    path: Path
    counts: dict[str, int]
    """Messages per topic."""
    parameters: bool
    """Whether the simulator node's parameters were recorded."""


def default_topics(*, namespace: str = '/', node: str = config.NODE_NAME) -> list[str]:
    """Return the topics recorded by default: the node's inputs, outputs and applied inputs, /clock, /diagnostics.

    The applied inputs (its parameter changes among them) are what validate replays exactly. The
    outputs include those of the features that are off by default (the outrigger reactions and the
    tipping margin, interface.STABILITY_OUTPUTS; the hook block's pose and sling, HOOK_OUTPUTS), as
    the inputs and applied inputs include the moving base's: a topic is subscribed once a publisher
    of it appears, so a run with a feature on keeps its topics and one without it has none of them.
    """
    names = [resolve(t.name, namespace=namespace, node=node) for t in INPUTS.values()]
    optional = (*STABILITY_OUTPUTS.values(), *HOOK_OUTPUTS.values())
    names += [resolve(t.name, namespace=namespace, node=node) for t in (*OUTPUTS.values(), *optional)]
    names += [resolve(t.name, namespace=namespace, node=node) for t in APPLIED.values()]
    return names + [x for x in EXTRA_TOPICS if x not in names]


def _duration(ns: int) -> dict[str, int]:
    sec, nsec = stamps.split(ns)
    return {'sec': sec, 'nsec': nsec}


def offered_qos_yaml(profiles: Iterable[QoSProfile]) -> str:
    """Return publishers' QoS profiles as rosbag2 metadata v9 ``offered_qos_profiles`` YAML."""
    items = [
        {
            'history': q.history.name.lower(),
            'depth': int(q.depth),
            'reliability': q.reliability.name.lower(),
            'durability': q.durability.name.lower(),
            'deadline': _duration(q.deadline.nanoseconds),
            'lifespan': _duration(q.lifespan.nanoseconds),
            'liveliness': q.liveliness.name.lower(),
            'liveliness_lease_duration': _duration(q.liveliness_lease_duration.nanoseconds),
            'avoid_ros_namespace_conventions': bool(q.avoid_ros_namespace_conventions),
        }
        for q in profiles
    ]
    return yaml.safe_dump(items, sort_keys=False)


def subscription_qos(profiles: list[QoSProfile]) -> QoSProfile:
    """Return the QoS that receives from all of these publishers (as ``ros2 bag record`` adapts)."""
    reliable = bool(profiles) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in profiles
    )
    latched = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles
    )
    return QoSProfile(
        depth=max(SUBSCRIPTION_DEPTH, APPLIED_DEPTH) if latched else SUBSCRIPTION_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _plain(value: Any) -> Any:
    """Return a parameter value as config expects it (arrays as lists)."""
    if isinstance(value, (list, tuple)) or type(value).__name__ == 'array':
        return list(value)
    return value


class Recorder(Node):
    """Subscribe raw to the selected topics as their publishers appear; write what comes in."""

    def __init__(
        self,
        writer: BagWriter,
        *,
        select: Callable[[str], bool],
        use_sim_time: bool = False,
        flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S,
        sim_node: str = f'/{config.NODE_NAME}',
        log: Callable[[str], None] = lambda _: None,
        context: Context | None = None,
    ) -> None:
        """Create the node, its discovery and flush timers and, with use_sim_time, /clock.

        Args:
            writer: An open streamed bag writer.
            select: Whether to record a topic, by absolute name.
            use_sim_time: Log at the sim time of the last /clock instead of the receive time.
            flush_interval_s: Longest time between flushes, s.
            sim_node: Fully qualified name of the simulator node whose parameters to record.
            log: Where progress lines go.
            context: rclpy context.

        """
        super().__init__(NODE_NAME, context=context, start_parameter_services=False)
        self._writer = writer
        self._select = select
        self._use_sim_time = use_sim_time
        self._sim_node = sim_node
        self._log = log
        self._recorded: dict[str, Any] = {}
        self._reliable: dict[str, bool] = {}
        self._skipped: set[str] = set()
        self._warned: set[str] = set()
        self._last_ns: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self.written = 0
        self.stopped_ns: int | None = None
        """When the recorder was stopped (system clock, ns): what DDS received later is not written."""
        self._pending_bytes = 0
        self.clock_ns: int | None = None
        self.parameters: dict[str, Any] | None = None
        self._param_request: Any = None
        self._param_clients: tuple[Any, Any, Any] | None = None
        self.error: str | None = None
        if use_sim_time:
            self.create_subscription(
                Clock, '/clock', self._on_clock,
                QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT),
            )
        self.create_timer(DISCOVERY_PERIOD_S, self._discover)
        self.create_timer(flush_interval_s, self.flush)
        self._discover()

    # Time ----------------------------------------------------------------------------------

    def _on_clock(self, msg: Any) -> None:
        self.clock_ns = stamps.stamp_ns(msg.clock)

    def _log_time(self, topic: str, info: dict[str, Any] | None) -> int:
        if self._use_sim_time:
            now = self.clock_ns or 0
        else:
            now = (info or {}).get('received_timestamp') or time.time_ns()
        return max(int(now), self._last_ns.get(topic, 0))

    # Discovery -----------------------------------------------------------------------------

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self._log(f'warning: {text}')

    def _discover(self) -> None:
        if self._use_sim_time and self.clock_ns is None:
            return
        self._fetch_parameters()
        for topic, types in self.get_topic_names_and_types():
            if topic in self._skipped or not self._select(topic):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if topic in self._recorded:
                self._check_late_publishers(topic, infos)
                continue
            if not infos:
                continue
            self._subscribe(topic, types, infos)

    def _subscribe(self, topic: str, types: list[str], infos: list[Any]) -> None:
        if len(types) != 1:
            self._skipped.add(topic)
            self._log(f'warning: {topic}: published with several types {types}, not recorded')
            return
        msgtype = types[0]
        store = jazzy_typestore()
        if msgtype not in store.fielddefs:
            self._skipped.add(topic)
            self._log(f'warning: {topic}: {msgtype} is not a ROS 2 Jazzy type, not recorded')
            return
        digests = {str(x.topic_type_hash) for x in infos} - {'', 'RIHS01_' + '0' * 64}
        if digests and digests != {store.hash_rihs01(msgtype)}:
            self._warn_once(
                f'{topic}:hash',
                f'{topic}: publishers type hash {sorted(digests)} differs from Jazzy {msgtype}',
            )
        try:
            cls = message_class(msgtype)
        except BagError as err:
            self._skipped.add(topic)
            self._log(f'warning: {topic}: {err}, not recorded')
            return
        profiles = [x.qos_profile for x in infos]
        self._writer.add_topic(topic, msgtype, qos=offered_qos_yaml(profiles))
        qos = subscription_qos(profiles)
        self._reliable[topic] = qos.reliability == ReliabilityPolicy.RELIABLE
        self.counts[topic] = 0
        self._recorded[topic] = self.create_subscription(
            cls, topic, lambda data, info, t=topic: self._on_ready(t, data, info),  # type: ignore[misc,arg-type]
            qos, raw=True,
        )
        kind = 'reliable' if self._reliable[topic] else 'best effort'
        self._log(f'recording {topic} [{msgtype}] ({kind}, {len(infos)} publisher(s))')

    def _check_late_publishers(self, topic: str, infos: list[Any]) -> None:
        if self._reliable.get(topic) and any(
            x.qos_profile.reliability != ReliabilityPolicy.RELIABLE for x in infos
        ):
            self._warn_once(
                f'{topic}:late',
                f'{topic}: a best-effort publisher appeared after the topic was subscribed'
                ' reliable; its messages are not recorded (start publishers before the recorder)',
            )

    # Parameters ----------------------------------------------------------------------------

    def _fetch_parameters(self) -> None:
        """Ask the simulator node for its parameters once its services are up.

        Three calls: the names it declared, their types, then the values of those that are set
        (get_parameters answers nothing at all if one name is undeclared or has no value).
        """
        if self.parameters is not None or self._param_request is not None:
            return
        if self._param_clients is None:
            base = self._sim_node
            self._param_clients = (
                self.create_client(ListParameters, f'{base}/list_parameters'),
                self.create_client(GetParameterTypes, f'{base}/get_parameter_types'),
                self.create_client(GetParameters, f'{base}/get_parameters'),
            )
        if not all(c.service_is_ready() for c in self._param_clients):
            return
        self._param_request = self._param_clients[0].call_async(ListParameters.Request())
        self._param_request.add_done_callback(self._on_parameter_names)

    def _failed_parameters(self, err: BaseException) -> None:
        self._warn_once('params', f'cannot get the parameters of {self._sim_node}: {err}')
        self._param_request = None  # asked again at the next poll

    def _on_parameter_names(self, future: Any) -> None:
        try:
            declared = set(future.result().result.names)
        except Exception as err:  # noqa: BLE001 - the call failed; retried
            self._failed_parameters(err)
            return
        if 'rate_hz' not in declared:
            self._param_request = None  # its services are up before its parameters: ask again
            return
        names = [s.name for s in config.PARAMETERS if s.name in declared]
        assert self._param_clients is not None
        self._param_request = self._param_clients[1].call_async(
            GetParameterTypes.Request(names=names)
        )
        self._param_request.add_done_callback(lambda f, n=names: self._on_parameter_types(n, f))

    def _on_parameter_types(self, names: list[str], future: Any) -> None:
        try:
            types = list(future.result().types)
        except Exception as err:  # noqa: BLE001 - the call failed; retried
            self._failed_parameters(err)
            return
        names = [n for n, t in zip(names, types, strict=False) if t != ParameterType.PARAMETER_NOT_SET]
        assert self._param_clients is not None
        self._param_request = self._param_clients[2].call_async(GetParameters.Request(names=names))
        self._param_request.add_done_callback(lambda f, n=names: self._on_parameters(n, f))

    def _on_parameters(self, names: list[str], future: Any) -> None:
        try:
            response = future.result()
        except Exception as err:  # noqa: BLE001 - the call failed; retried
            self._failed_parameters(err)
            return
        if len(response.values) != len(names):
            self._failed_parameters(RuntimeError('parameters changed while being read'))
            return
        values = {}
        for name, value in zip(names, response.values, strict=True):
            plain = _plain(parameter_value_to_python(value))
            if plain is not None:  # not set: its default applies, as config.resolve gives it
                values[name] = plain
        try:
            config.to_sim_params(values)
            text = config.dump_param_file(values)
        except Exception as err:  # noqa: BLE001 - an odd node; the bag needs --params then
            self._warn_once('params', f'parameters of {self._sim_node} not usable: {err}')
            self.parameters = {}
            return
        self.parameters = values
        self._writer.set_custom_data(PARAMS_KEY, text)
        self._log(f'recorded the parameters of {self._sim_node} ({len(values)} values)')

    # Messages ------------------------------------------------------------------------------

    def _on_ready(self, topic: str, data: bytes, info: dict[str, Any] | None) -> None:
        """Write the message the executor took, then the others waiting on its topic (TAKE_BATCH in all).

        The executor takes one message per wait, and rebuilding its wait set costs several times
        what writing a message does: taken in batches, the recorder keeps pace on a busy machine.
        """
        self._on_message(topic, data, info)
        sub = self._recorded[topic]
        for _ in range(TAKE_BATCH - 1):
            if self.error is not None:
                return
            try:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, True)
            except InvalidHandle:  # destroyed: the recorder is stopping
                return
            if taken is None:
                return
            self._on_message(topic, *taken)

    def _on_message(self, topic: str, data: bytes, info: dict[str, Any] | None) -> None:
        if self.error is not None:
            return
        if self.stopped_ns is not None and (info or {}).get('received_timestamp', 0) > self.stopped_ns:
            return  # came after the stop
        time_ns = self._log_time(topic, info)
        try:
            self._writer.write_raw(topic, time_ns, data)
        except BagError as err:
            self.error = str(err)
            return
        self._last_ns[topic] = time_ns
        self.counts[topic] += 1
        self.written += 1
        self._pending_bytes += len(data)
        if self._pending_bytes >= FLUSH_BYTES:
            self.flush()

    def flush(self) -> None:
        """Flush the bag (timer callback; also on volume)."""
        if self.error is not None:
            return
        self._pending_bytes = 0
        try:
            self._writer.flush()
        except BagError as err:
            self.error = str(err)


def _write_what_came(executor: SingleThreadedExecutor, node: Recorder) -> None:
    """Write the messages DDS holds for the stopping recorder (at most STOP_WRITE_S).

    A recorder that was behind (a flood, a busy machine) would otherwise drop what it had
    already received. What DDS received after the stop is taken and left out, so publishers
    that go on do not keep it writing. Done when IDLE_SPINS executor turns in a row write nothing.
    """
    node.stopped_ns = time.time_ns()  # the clock of the DDS receive times
    deadline = time.monotonic() + STOP_WRITE_S
    idle = 0
    while idle < IDLE_SPINS and time.monotonic() < deadline:
        written = node.written
        executor.spin_once(timeout_sec=0.0)
        if node.error is not None:
            raise BagError(node.error)
        idle = 0 if node.written != written else idle + 1


def _check_topics(topics: Iterable[str]) -> None:
    for topic in topics:
        try:
            validate_full_topic_name(topic)
        except Exception as err:  # noqa: BLE001 - rclpy raises its own exception types
            msg = f'invalid topic {topic!r}: {one_line(err)}'
            raise BagError(msg) from None


def record(
    options: RecordOptions,
    *,
    stop: threading.Event | None = None,
    log: Callable[[str], None] = log_line,
) -> RecordSummary:
    """Record until SIGINT, SIGTERM, ``stop`` or the duration; close the bag complete.

    Args:
        options: What to record, where and how.
        stop: Set it to stop (for callers in other threads); signals are handled only when
            called from the main thread.
        log: Where progress lines go.

    Returns:
        What was written.

    Raises:
        BagError: The bag cannot be created or written, a topic name is invalid, or no
            /clock came within clock_wait_s with use_sim_time.

    """
    try:
        number('flush interval', options.flush_interval_s, low=0.0, high=1.0e6, low_open=True, smallest=1e-3,
               unit=' s')
        number('clock wait', options.clock_wait_s, low=0.0, high=1.0e6, unit=' s')
        if options.duration_s is not None:
            number('duration', options.duration_s, low=0.0, high=1.0e9, low_open=True, smallest=1e-3, unit=' s')
    except NumberError as exc:
        raise BagError(str(exc)) from None
    topics = tuple(options.topics) or tuple(
        default_topics(namespace=options.namespace, node=options.node)
    )
    _check_topics(topics)
    try:
        validate_node_name(options.node)
    except Exception as err:  # noqa: BLE001 - rclpy raises its own exception types
        msg = f'invalid node name {options.node!r}: {one_line(err)}'
        raise BagError(msg) from None
    wanted = set(topics)

    def select(topic: str) -> bool:
        if options.all_topics:
            return topic not in NOT_WITH_ALL
        return topic in wanted

    stop = stop or threading.Event()
    custom = {
        SOURCE_KEY: 'record',
        LOG_TIME_KEY: 'sim' if options.use_sim_time else 'receive',
        'crane_wind_sim.version': __version__,
    }
    writer = BagWriter(
        options.out, storage=options.storage, custom_data=custom,
        overwrite=options.overwrite, atomic=False,
    )
    ns = '/' + options.namespace.strip('/')
    sim_node = f'{ns.rstrip("/")}/{options.node}'
    writer.open()
    previous = install_stop_signals(stop)
    context = Context()
    node = None
    try:
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        node = Recorder(
            writer, select=select, use_sim_time=options.use_sim_time,
            flush_interval_s=options.flush_interval_s, sim_node=sim_node, log=log,
            context=context,
        )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        where = 'all topics' if options.all_topics else f'{len(topics)} topics'
        log(f'recording {where} to {options.out} ({options.storage}); Ctrl-C to stop')
        start = time.monotonic()
        while not stop.is_set():
            written = node.written
            executor.spin_once(timeout_sec=0.05)
            if node.error is not None:
                raise BagError(node.error)
            if node.written != written:
                time.sleep(BATCH_WAIT_S)  # let more come in: one wake-up writes them all
            elapsed = time.monotonic() - start
            if options.duration_s is not None and elapsed >= options.duration_s:
                break
            if options.use_sim_time and node.clock_ns is None and elapsed > options.clock_wait_s:
                msg = (
                    f'no /clock within {options.clock_wait_s:g} s: --use-sim-time needs a'
                    ' publisher of /clock (the node with publish_clock: true, or play --clock)'
                )
                raise BagError(msg)
        _write_what_came(executor, node)
        counts = dict(node.counts)
        params = bool(node.parameters)
    except BaseException:
        if node is None or not any(node.counts.values()):
            writer.abort()  # nothing recorded: leave no empty bag behind
        raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        restore_signals(previous)
        if writer.is_open:
            writer.close()
    total = sum(counts.values())
    log(f'wrote {options.out}: {total} messages on {len(counts)} topics')
    if not params:
        log(f'warning: no parameters of {sim_node} recorded; validate needs --params')
    return RecordSummary(options.out, counts, params)
