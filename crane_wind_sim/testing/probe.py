"""Probe: a ROS node of the test's own on a context of its own, that publishes, listens, calls and waits.

A test talks to what it tests (the simulator, a recorder, a player, a controller) through a
probe. The probe spins only inside its own calls (``spin``, ``wait_for`` and the calls that wait),
and so does every node added to it (``add_node``): nothing runs behind the test's back, and every
wait has a wall-time deadline that fails the test naming what was awaited. CraneSim is a probe
with the simulator beside it.

Topic and service names are absolute, or relative to the root namespace; ``~/name`` is the
simulator's own (``/crane_wind_sim/name``), as crane_wind_sim.messages.interface.resolve() says.
Messages go out as rosbags messages (serialized to CDR) or raw bytes, and come in raw, with the
time they came (:class:`Received`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Self

from ..messages import interface
from . import waiting
from .messages import Received

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

# rclpy is imported inside the functions: loading the plugin must not need a ROS install.

QUEUE_DEPTH = 1000
"""Depth of the probe's publishers and subscriptions unless told otherwise (reliable)."""
PROBE_NODE = 'crane_sim_test_probe'
"""The probe node's name unless told otherwise."""


def reliable(depth: int = QUEUE_DEPTH) -> QoSProfile:
    """Return the probe's default QoS: reliable, volatile, keep the last depth messages."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


class Probe:
    """A node of the test's own, with its own context and executor (see the module doc).

    Attributes:
        context: The rclpy context (``context=probe.context`` makes a node that add_node() spins).
        executor: The single-threaded executor that spins the probe and the nodes added.
        probe: The probe's rclpy node (graph queries: ``count_subscribers``, ``get_*_info_by_topic``).
        timeout: The default deadline of each wait, s of wall time.
        received: Absolute topic -> what the probe received on it (listen()).
        publishers: Absolute topic -> the probe's publisher on it (publisher()).
    """

    def __init__(self, *, domain_id: int | None = None, name: str = PROBE_NODE, timeout: float = 20.0,
                 parameter_services: bool = False) -> None:
        """Initialise a context on domain_id (default: ROS_DOMAIN_ID, else 0) and start the probe node in it."""
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.timeout = timeout
        self.received: dict[str, Received] = {}
        self.publishers: dict[str, Any] = {}
        self._subscriptions: dict[str, Any] = {}
        self._clients: dict[str, Any] = {}
        self._owned: list[Any] = []
        self.closed = False
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        try:
            self.probe: Node = Node(name, context=self.context, start_parameter_services=parameter_services)
        except BaseException:
            self.executor.shutdown()
            rclpy.try_shutdown(context=self.context)
            raise
        self.executor.add_node(self.probe)

    def topic(self, name: str) -> str:
        """Return the absolute name of a topic or service (see the module doc)."""
        return interface.resolve(name)

    def add_node(self, node: Node, *, own: bool = False) -> None:
        """Spin a node made with ``context=probe.context`` with the probe; own: destroy it at close()."""
        self.executor.add_node(node)
        if own:
            self._owned.append(node)

    def remove_node(self, node: Node) -> None:
        """Spin a node no more (it is not destroyed)."""
        self.executor.remove_node(node)
        if node in self._owned:
            self._owned.remove(node)

    # Spinning and waiting ----------------------------------------------------------------------

    def spin(self, timeout: float = 0.01) -> None:
        """Run the callbacks that are ready, waiting at most timeout s for one."""
        self.executor.spin_once(timeout_sec=timeout)

    def wait_for(self, condition: Callable[[], bool], *, timeout: float | None = None,
                 what: str = 'a condition') -> None:
        """Spin until condition() holds (wall-time deadline timeout s, default self.timeout).

        Raises:
            AssertionError: Not in time (a test failure); the message names what.
        """
        waiting.wait_for(condition, self.spin, timeout=timeout or self.timeout, what=what)

    # Publishing --------------------------------------------------------------------------------

    def publisher(self, topic: str, msgtype: str, qos: QoSProfile | None = None, *, wait: bool = True,
                  timeout: float | None = None) -> Any:
        """Return the probe's publisher on topic (made once, of a type name); if wait, once it has a subscriber.

        It takes raw CDR bytes and rclpy messages alike.
        """
        from ..ros.convert import message_class

        name = self.topic(topic)
        pub = self.publishers.get(name)
        if pub is None:
            pub = self.probe.create_publisher(message_class(msgtype), name, qos or reliable())
            self.publishers[name] = pub
        if wait:
            self.wait_subscribed(name, timeout=timeout)
        return pub

    def wait_subscribed(self, topic: str, *, every: bool = False, node: str | None = None,
                        timeout: float | None = None) -> None:
        """Wait until the probe's publisher on topic has matched a subscription.

        every: and as many as the graph shows on topic (a subscription shows there before it has
        matched, and what is published until then is lost to it); node: and one of them is of the
        node of that name.
        """
        name = self.topic(topic)
        pub = self.publishers[name]

        def matched() -> bool:
            count = pub.get_subscription_count()
            if count == 0:
                return False
            if not every and node is None:
                return True
            subs = self.probe.get_subscriptions_info_by_topic(name)
            if every and count < len(subs):
                return False
            return node is None or any(s.node_name == node for s in subs)

        self.wait_for(matched, timeout=timeout, what=f'the subscribers of {name}')

    def publish(self, topic: str, msg: Any, qos: QoSProfile | None = None) -> None:
        """Publish a rosbags message on topic (serialized); waits until the publisher has a subscriber."""
        self.publisher(topic, msg.__msgtype__, qos).publish(interface.serialize(msg))

    def publish_raw(self, topic: str, msgtype: str, data: bytes, qos: QoSProfile | None = None) -> None:
        """Publish raw CDR bytes on topic; waits until the publisher has a subscriber."""
        self.publisher(topic, msgtype, qos).publish(data)

    # Listening ---------------------------------------------------------------------------------

    def listen(self, topic: str, msgtype: str, qos: QoSProfile | None = None, *, wait: bool = True,
               timeout: float | None = None) -> Received:
        """Subscribe to a topic (once, raw); return its buffer. If wait, until the graph shows a publisher.

        The buffer keeps each message's bytes and the monotonic time it came (Received.times_ns).
        """
        from ..ros.convert import message_class

        name = self.topic(topic)
        if name not in self.received:
            box = Received(name, msgtype)
            self.received[name] = box
            self._subscriptions[name] = self.probe.create_subscription(
                message_class(msgtype), name, box.add, qos or reliable(), raw=True)
        if wait:
            sub = self._subscriptions[name]
            self.wait_for(lambda: sub.get_publisher_count() > 0, timeout=timeout, what=f'a publisher of {name}')
        return self.received[name]

    # The graph ---------------------------------------------------------------------------------

    def others(self, topic: str) -> tuple[int, int]:
        """Return how many subscriptions and publishers the graph shows on topic besides the probe's own."""
        name = self.topic(topic)
        me = self.probe.get_name()
        subs = sum(1 for i in self.probe.get_subscriptions_info_by_topic(name) if i.node_name != me)
        pubs = sum(1 for i in self.probe.get_publishers_info_by_topic(name) if i.node_name != me)
        return subs, pubs

    def wait_matched(self, topic: str, *, subscribers: int = 0, publishers: int = 0,
                     timeout: float | None = None) -> None:
        """Wait until others subscribe to / publish on topic, and the probe's publisher there has matched them.

        Waits until the graph shows at least that many subscriptions and publishers on topic
        besides the probe's own, and until matched(topic, subscriptions, publishers) holds.
        """
        name = self.topic(topic)

        def ready() -> bool:
            subs, pubs = self.others(name)
            return subs >= subscribers and pubs >= publishers and self.matched(name, subs, pubs)

        what = f'{subscribers} subscriber(s) and {publishers} publisher(s) on {name}'
        self.wait_for(ready, timeout=timeout, what=what)

    def matched(self, topic: str, subscribers: int, publishers: int) -> bool:
        """Tell whether the probe's publisher on topic (if any) has matched subscribers subscriptions."""
        mine = self.publishers.get(self.topic(topic))
        return mine is None or mine.get_subscription_count() >= subscribers

    # Services ----------------------------------------------------------------------------------

    def client(self, srv_type: Any, service: str, *, timeout: float | None = None) -> Any:
        """Return the probe's client of a service (made once), once the service is there."""
        name = self.topic(service)
        client = self._clients.get(name)
        if client is None:
            client = self.probe.create_client(srv_type, name)
            self.wait_for(client.service_is_ready, timeout=timeout, what=f'the service {name}')
            self._clients[name] = client
        return client

    def call(self, srv_type: Any, service: str, request: Any = None, *, timeout: float | None = None) -> Any:
        """Call a service (request default: an empty one) and return its response (deadline timeout s each wait)."""
        client = self.client(srv_type, service, timeout=timeout)
        future = client.call_async(srv_type.Request() if request is None else request)
        self.wait_for(future.done, timeout=timeout, what=f'the answer of {self.topic(service)}')
        return future.result()

    def trigger(self, service: str, *, timeout: float | None = None) -> Any:
        """Call a std_srvs/Trigger service; return its response."""
        from std_srvs.srv import Trigger

        return self.call(Trigger, service, timeout=timeout)

    # Teardown ----------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop spinning, destroy the nodes owned and the probe, shut the context down (once)."""
        import rclpy

        if self.closed:
            return
        self.closed = True
        self.executor.shutdown()
        for node in reversed(self._owned):
            node.destroy_node()
        self.probe.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> Self:
        """Return self."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close."""
        self.close()
