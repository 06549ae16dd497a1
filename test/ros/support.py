"""Harnesses shared by the node's tests: the node in-process, and the executable over DDS."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from crane_wind_sim.messages import interface
from crane_wind_sim.ros.convert import message_class
from crane_wind_sim.ros.launch import Launched, LaunchTimeout, wait_for
from crane_wind_sim.ros.node import CraneSimNode

ROOT = Path(__file__).resolve().parents[2]
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE_WIND = {
    'qos_overrides./wind/speed.subscription.reliability': 'reliable',
    'qos_overrides./wind/velocity.subscription.reliability': 'reliable',
}
"""Overrides that make the wind subscriptions reliable, so that lockstep tests lose nothing."""


def node_command() -> list[str]:
    """Return the command that starts the node's executable (before its --ros-args).

    The colcon-installed script (install/crane_wind_sim/lib/crane_wind_sim/crane_sim) can be
    put here, or named by the environment variable CRANE_SIM_EXECUTABLE.
    """
    exe = os.environ.get('CRANE_SIM_EXECUTABLE')
    if exe:
        return [exe]
    return [sys.executable, '-m', 'crane_wind_sim.ros.executable']


def ros_args(params: Mapping[str, Any]) -> list[str]:
    """Return --ros-args -p name:=value ... for a parameter mapping."""
    out = ['--ros-args']
    for name, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else repr(value) if isinstance(value, str) else str(value)
        out += ['-p', f'{name}:={text}']
    return out


class Harness:
    """A probe node beside the node under test, sharing one context and one executor."""

    def __init__(self, ctx: Context, probe: Node, executor: SingleThreadedExecutor, node: CraneSimNode | None) -> None:
        """Wrap the parts; see running() and probing()."""
        self.ctx = ctx
        self.probe = probe
        self.executor = executor
        self.node = node
        self._publishers: dict[str, Any] = {}
        self.received: dict[str, list[bytes]] = {}

    def spin(self, timeout: float = 0.01) -> None:
        """Spin the executor once."""
        self.executor.spin_once(timeout_sec=timeout)

    def until(self, condition: Callable[[], bool], *, timeout: float = 10.0, what: str = 'a condition') -> None:
        """Spin until condition holds; AssertionError (a test failure) if not within timeout s."""
        try:
            wait_for(condition, self.spin, timeout=timeout, what=what)
        except LaunchTimeout as exc:
            raise AssertionError(str(exc)) from None

    def publisher(self, topic: str, msgtype: str, qos: QoSProfile = RELIABLE) -> Any:
        """Return a publisher on topic, made once, after it has matched a subscription."""
        if topic not in self._publishers:
            pub = self.probe.create_publisher(message_class(msgtype), topic, qos)
            self.until(lambda: pub.get_subscription_count() > 0, what=f'a subscriber on {topic}')
            self._publishers[topic] = pub
        return self._publishers[topic]

    def publish(self, topic: str, msg: Any, qos: QoSProfile = RELIABLE) -> None:
        """Publish a rosbags message (or raw bytes with msgtype given by a message) on topic."""
        pub = self.publisher(topic, msg.__msgtype__, qos)
        pub.publish(interface.serialize(msg))

    def publish_raw(self, topic: str, msgtype: str, data: bytes, qos: QoSProfile = RELIABLE) -> None:
        """Publish raw CDR bytes on topic."""
        self.publisher(topic, msgtype, qos).publish(data)

    def listen(self, topic: str, msgtype: str, qos: QoSProfile = RELIABLE, *, timeout: float = 60.0) -> list[bytes]:
        """Collect the raw messages of a topic (once matched) into self.received[topic]; return that list."""
        box: list[bytes] = []
        self.received[topic] = box
        sub = self.probe.create_subscription(message_class(msgtype), topic, box.append, qos, raw=True)
        self.until(lambda: sub.get_publisher_count() > 0, timeout=timeout, what=f'a publisher on {topic}')
        return box

    def messages(self, topic: str, msgtype: str) -> list[Any]:
        """Return the messages received on topic, deserialized (rosbags objects)."""
        return [interface.deserialize(b, msgtype) for b in self.received[topic]]

    def call(self, srv_type: Any, name: str, request: Any, *, timeout: float = 10.0) -> Any:
        """Call a service and return its response."""
        key = f'client:{name}'
        client = self._publishers.get(key)
        if client is None:
            client = self.probe.create_client(srv_type, name)
            self.until(client.service_is_ready, timeout=timeout, what=f'service {name}')
            self._publishers[key] = client
        future = client.call_async(request)
        self.until(future.done, timeout=timeout, what=f'the response of {name}')
        return future.result()


def overrides(params: Mapping[str, Any]) -> list[Parameter]:
    """Return rclpy parameter overrides of a mapping."""
    return [Parameter(name, value=value) for name, value in params.items()]


@contextmanager
def probing(domain_id: int) -> Iterator[Harness]:
    """Yield a harness with only a probe node (the node under test runs elsewhere)."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    executor = SingleThreadedExecutor(context=ctx)
    probe = Node('probe', context=ctx)
    executor.add_node(probe)
    try:
        yield Harness(ctx, probe, executor, None)
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.shutdown(context=ctx)


@contextmanager
def running(params: Mapping[str, Any], domain_id: int) -> Iterator[Harness]:
    """Yield a harness with the node built in-process with params as overrides."""
    with probing(domain_id) as h:
        node = CraneSimNode(context=h.ctx, parameter_overrides=overrides(params))
        h.node = node
        h.executor.add_node(node)
        try:
            yield h
        finally:
            h.executor.remove_node(node)
            node.destroy_node()


class Process(Launched):
    """The node's executable running in a subprocess."""

    def __init__(self, args: list[str], *, env: Mapping[str, str] | None = None) -> None:
        """Start node_command() + args with the test's environment (its ROS_DOMAIN_ID)."""
        super().__init__([*node_command(), *args], name='crane_sim', env=env, cwd=ROOT, stderr_apart=True)

    def stop(self, sig: int = signal.SIGTERM, *, timeout: float = 10.0) -> tuple[int, str, str]:
        """Send sig, wait for the exit; return (exit code, stdout, stderr)."""
        if self.running:
            self.popen.send_signal(sig)
        try:
            code = self.wait(timeout=timeout)
        except LaunchTimeout:
            self.kill()
            raise AssertionError(f'the node did not stop within {timeout:g} s:\n{self.stderr()}') from None
        return code, self.output(), self.stderr()


def run_to_exit(args: list[str], *, timeout: float = 20.0) -> subprocess.CompletedProcess[str]:
    """Run the executable with args until it exits by itself."""
    return subprocess.run(
        [*node_command(), *args], cwd=ROOT, env=dict(os.environ), stdin=subprocess.DEVNULL,
        capture_output=True, text=True, timeout=timeout, check=False,
    )


def numbers(obj: Any) -> Iterator[float]:
    """Yield every floating-point number inside a rosbags message."""
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, np.ndarray):
        yield from (float(v) for v in obj.ravel())
    elif hasattr(obj, '__dataclass_fields__'):
        for name in obj.__dataclass_fields__:
            yield from numbers(getattr(obj, name))


def all_finite(raw: list[bytes], msgtype: str) -> bool:
    """Return whether every number of every raw message of msgtype is finite."""
    return all(math.isfinite(v) for data in raw for v in numbers(interface.deserialize(data, msgtype)))


# Inputs and steps -----------------------------------------------------------------------

TOPIC = {  # the node's input topics by interface.INPUTS key, in the root namespace
    'wind_speed': '/wind/speed',
    'wind_velocity': '/wind/velocity',
    'joint_commands': '/joint_commands',
    'commands': '/crane_wind_sim/commands',
    'base_acceleration': '/base/acceleration',
}


def send(h: Harness, key: str, msg: Any) -> None:
    """Publish an input and spin until the node has queued or counted it."""
    before = h.node.counts()[key].received
    h.publish(TOPIC[key], msg)
    h.until(lambda: h.node.counts()[key].received > before, what=f'the node to receive {key}')


def step(h: Harness, n: int = 1) -> list[Any]:
    """Call ~/step n times; return the responses."""
    return [h.call(Trigger, '/crane_wind_sim/step', Trigger.Request()) for _ in range(n)]
