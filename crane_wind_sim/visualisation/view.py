"""Watch a live run in Foxglove with nothing but pip: what ``crane-wind-sim view`` runs.

A Foxglove WebSocket server (foxglove-sdk) on ws://127.0.0.1:PORT (loopback only), fed from DDS:
each selected topic is subscribed raw, as its first publisher appears in the ROS graph (polled
every DISCOVERY_PERIOD_S, with the QoS that receives from all its publishers, as `record` does),
and served as it is, with no conversion: a channel per topic, named by the topic, its schema the
topic's ROS 2 type as ros2msg text (the .msg definition with its dependencies, as MCAP files of
ROS 2 bags hold it), its encoding cdr, and each message's CDR bytes logged at their receive
time. The Foxglove app (or app.foxglove.dev) decodes them as it decodes a ROS 2 connection, so
foxglove/crane_wind_sim.json shows the crane.

Topics by default: the simulator node's inputs and outputs, /clock, /diagnostics, its markers,
/tf and /tf_static, and the outriggers' two (served once the node publishes them: stability.enabled).
The last message of a latched topic (/tf_static) is served again every
LATCHED_REPEAT_S, so that a client that connects later gets it too. A type that rclpy cannot
import here (tf2_msgs/msg/TFMessage without a ROS install) or that is not a ROS 2 Jazzy type is
reported once and skipped.

The SDK speaks the subprotocol foxglove.sdk.v1 (the Foxglove WebSocket protocol: serverInfo,
advertise, subscribe, binary message data).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_full_topic_name import validate_full_topic_name

from .. import config
from ..bag.record import NOT_WITH_ALL, default_topics, subscription_qos
from ..bag.runtime import install_stop_signals, log_line, message_class, restore_signals
from ..errors import BagError, ViewError
from ..messages import frames
from ..messages.interface import STABILITY_OUTPUTS, resolve
from ..messages.markers import TOPIC as MARKERS_TOPIC
from ..messages.typestore import jazzy_typestore

DEFAULT_PORT = 8765
"""Foxglove's default port: the app's *Open connection* proposes ws://localhost:8765."""
HOST = '127.0.0.1'
"""Loopback only: the server is not reachable from other machines."""
DISCOVERY_PERIOD_S = 0.1
"""How often the graph is polled for new publishers, s."""
LATCHED_REPEAT_S = 1.0
"""How often the last message of a latched topic (/tf_static) is served again, for later clients, s."""
NODE_NAME = 'crane_wind_sim_view'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'


class ViewOptions(NamedTuple):
    """What to serve, and where."""

    port: int = DEFAULT_PORT
    """TCP port on 127.0.0.1; 0 takes a free one (printed)."""
    topics: tuple[str, ...] = ()
    """Absolute topic names; empty: view_topics()."""
    all_topics: bool = False
    """Serve every published topic (but /rosout and /parameter_events)."""
    namespace: str = '/'
    node: str = config.NODE_NAME
    duration_s: float | None = None
    """Stop after this many seconds (wall time); None: at SIGINT or SIGTERM."""


def view_topics(*, namespace: str = '/', node: str = config.NODE_NAME) -> list[str]:
    """Return the topics served by default: record's, the node's markers, /tf, /tf_static and the outriggers'."""
    names = default_topics(namespace=namespace, node=node)
    extra = [resolve(MARKERS_TOPIC.name, namespace=namespace, node=node), frames.TF_TOPIC, frames.TF_STATIC_TOPIC,
             *(resolve(o.name, namespace=namespace, node=node) for o in STABILITY_OUTPUTS.values())]
    return names + [x for x in extra if x not in names]


def schema_text(msgtype: str) -> str:
    """Return the ros2msg schema of a Jazzy type: its definition, then each dependency's."""
    text, _ = jazzy_typestore().generate_msgdef(msgtype, ros_version=2)
    return text


class Viewer(Node):
    """Subscribe raw to the selected topics as they appear; log each message on its Foxglove channel."""

    def __init__(
        self,
        channel: Callable[[str, str], Any],
        *,
        select: Callable[[str], bool],
        log: Callable[[str], None] = lambda _: None,
        context: Context | None = None,
    ) -> None:
        """Create the node and its discovery timer.

        Args:
            channel: Makes the Foxglove channel of (topic, msgtype); its log(data, log_time=ns) serves.
            select: Whether to serve a topic, by absolute name.
            log: Where progress lines go.
            context: rclpy context.
        """
        super().__init__(NODE_NAME, context=context, start_parameter_services=False)
        self._channel = channel
        self._select = select
        self._log = log
        self._served: dict[str, Any] = {}
        self._skipped: set[str] = set()
        self._latched: dict[str, tuple[Any, bytes]] = {}
        """The last message of each latched (transient local) topic, with its channel."""
        self.counts: dict[str, int] = {}
        self.create_timer(DISCOVERY_PERIOD_S, self._discover)
        self._discover()

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._served or topic in self._skipped or not self._select(topic):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if infos:
                self._subscribe(topic, types, infos)

    def _skip(self, topic: str, why: str) -> None:
        self._skipped.add(topic)
        self._log(f'warning: {topic}: {why}, not served')

    def _subscribe(self, topic: str, types: list[str], infos: list[Any]) -> None:
        if len(types) != 1:
            self._skip(topic, f'published with several types {types}')
            return
        msgtype = types[0]
        if msgtype not in jazzy_typestore().fielddefs:
            self._skip(topic, f'{msgtype} is not a ROS 2 Jazzy type')
            return
        try:
            cls = message_class(msgtype)
        except BagError as err:
            self._skip(topic, str(err))
            return
        channel = self._channel(topic, msgtype)
        self.counts[topic] = 0
        latched = any(x.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for x in infos)

        def on_message(data: bytes, info: dict[str, Any] | None) -> None:
            channel.log(data, log_time=(info or {}).get('received_timestamp') or time.time_ns())
            self.counts[topic] += 1
            if latched:
                self._latched[topic] = (channel, data)

        self._served[topic] = self.create_subscription(
            cls, topic, on_message, subscription_qos([x.qos_profile for x in infos]), raw=True,  # type: ignore[arg-type]
        )
        self._log(f'serving {topic} [{msgtype}]')


    def repeat_latched(self) -> None:
        """Serve the last message of each latched topic again, now.

        A latched message (/tf_static) comes once, when the viewer subscribes; a Foxglove client
        that subscribes later would never get it. Served again every LATCHED_REPEAT_S, it reaches
        every client within that time.
        """
        now = time.time_ns()
        for channel, data in self._latched.values():
            channel.log(data, log_time=now)


def _check(options: ViewOptions) -> tuple[str, ...]:
    if not 0 <= options.port <= 65535:
        msg = f'--port must be in 0..65535, got {options.port}'
        raise ViewError(msg)
    if options.duration_s is not None and not options.duration_s > 0.0:
        msg = f'--duration must be positive, got {options.duration_s!r}'
        raise ViewError(msg)
    topics = tuple(options.topics) or tuple(view_topics(namespace=options.namespace, node=options.node))
    for topic in topics:
        try:
            validate_full_topic_name(topic)
        except Exception as err:  # noqa: BLE001 - rclpy raises its own exception types
            msg = f'invalid topic {topic!r}: {" ".join(str(err).split())}'
            raise ViewError(msg) from None
    return topics


def view(
    options: ViewOptions,
    *,
    stop: threading.Event | None = None,
    log: Callable[[str], None] = log_line,
) -> dict[str, int]:
    """Serve until SIGINT, SIGTERM, stop or the duration; return the messages served per topic.

    Raises:
        ViewError: A bad option, the port is taken, or foxglove-sdk is missing.
    """
    topics = _check(options)
    try:
        import foxglove
    except ImportError:
        msg = 'foxglove-sdk is not installed (pip install -r requirements.txt installs it)'
        raise ViewError(msg) from None
    wanted = set(topics)

    def select(topic: str) -> bool:
        return topic not in NOT_WITH_ALL if options.all_topics else topic in wanted

    fox = foxglove.Context()
    try:
        server = foxglove.start_server(name='crane_wind_sim', host=HOST, port=options.port, context=fox)
    except Exception as err:  # noqa: BLE001 - the SDK raises its own types for a taken port
        msg = f'cannot serve on {HOST}:{options.port}: {" ".join(str(err).split())}'
        raise ViewError(msg) from None
    channels: list[Any] = []

    def channel(topic: str, msgtype: str) -> Any:
        schema = foxglove.Schema(name=msgtype, encoding=SCHEMA_ENCODING, data=schema_text(msgtype).encode())
        channels.append(foxglove.Channel(topic, schema=schema, message_encoding=MESSAGE_ENCODING, context=fox))
        return channels[-1]

    stop = stop or threading.Event()
    previous = install_stop_signals(stop)
    context = Context()
    node = None
    try:
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        node = Viewer(channel, select=select, log=log, context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        where = 'every published topic' if options.all_topics else f'{len(topics)} topics'
        log(f'serving {where} on ws://{HOST}:{server.port} (Foxglove: Open connection, '
            f'ws://localhost:{server.port}); Ctrl-C to stop')
        start = time.monotonic()
        repeat = start + LATCHED_REPEAT_S
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= repeat:
                node.repeat_latched()
                repeat += LATCHED_REPEAT_S
            if options.duration_s is not None and time.monotonic() - start >= options.duration_s:
                break
        counts = dict(node.counts)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        restore_signals(previous)
        for c in channels:
            c.close()
        server.stop()
    log(f'served {sum(counts.values())} messages on {len(counts)} topics')
    return counts

