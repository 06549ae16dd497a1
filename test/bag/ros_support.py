"""Harnesses for the record and play tests: a probe node in-process, commands in subprocesses."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from crane_wind_sim.bag.runtime import message_class
from crane_wind_sim.ros.launch import Launched, LaunchTimeout

ROOT = Path(__file__).resolve().parents[2]
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)


class Probe:
    """A node of the test's own: publishers, raw subscriptions, service calls, waiting."""

    def __init__(self, ctx: Context, node: Node, executor: SingleThreadedExecutor) -> None:
        """Wrap an initialised context, node and executor."""
        self.ctx, self.node, self.executor = ctx, node, executor
        self.received: dict[str, list[tuple[int, bytes]]] = {}

    def spin(self, timeout: float = 0.02) -> None:
        """Run callbacks for at most timeout seconds."""
        self.executor.spin_once(timeout_sec=timeout)

    def until(self, condition: Callable[[], bool], *, timeout: float = 20.0, what: str = 'a condition') -> None:
        """Spin until condition holds; fail after timeout seconds, naming what was awaited."""
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')
            self.spin()

    def publisher(self, topic: str, msgtype: str, qos: QoSProfile = RELIABLE) -> Any:
        """Create a publisher of a type name."""
        return self.node.create_publisher(message_class(msgtype), topic, qos)

    def listen(self, topic: str, msgtype: str, qos: QoSProfile = RELIABLE) -> list[tuple[int, bytes]]:
        """Subscribe raw; return the list that fills with (monotonic ns, CDR bytes)."""
        box = self.received.setdefault(topic, [])
        self.node.create_subscription(
            message_class(msgtype), topic, lambda data: box.append((time.monotonic_ns(), data)), qos,
            raw=True,
        )
        return box

    def subscribers(self, topic: str) -> int:
        """Return how many subscriptions the graph shows on a topic."""
        return len(self.node.get_subscriptions_info_by_topic(topic))

    def publishers(self, topic: str) -> int:
        """Return how many publishers the graph shows on a topic."""
        return len(self.node.get_publishers_info_by_topic(topic))

    def trigger(self, service: str, *, timeout: float = 20.0) -> Any:
        """Call a std_srvs/Trigger service and return its response."""
        client = self.node.create_client(Trigger, service)
        self.until(client.service_is_ready, timeout=timeout, what=f'service {service}')
        future = client.call_async(Trigger.Request())
        self.until(future.done, timeout=timeout, what=f'a response of {service}')
        return future.result()


@contextmanager
def probe(name: str = 'probe') -> Iterator[Probe]:
    """Yield a probe node on its own context (the test's ROS_DOMAIN_ID)."""
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    node = Node(name, context=ctx)
    executor.add_node(node)
    try:
        yield Probe(ctx, node, executor)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


@contextmanager
def in_thread(target: Callable[[threading.Event], Any]) -> Iterator[dict[str, Any]]:
    """Run target(stop) in a thread; on exit set stop and join; the dict gets 'result' or 'error'."""
    stop = threading.Event()
    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out['result'] = target(stop)
        except BaseException as err:  # noqa: BLE001 - handed to the test
            out['error'] = err

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        yield out
    finally:
        stop.set()
        thread.join(timeout=30.0)
        assert not thread.is_alive(), 'the thread did not stop'
    if 'error' in out:
        raise out['error']


class Command(Launched):
    """``python -m crane_wind_sim ARGS`` (or another module) in a subprocess."""

    def __init__(self, args: list[str], *, module: str = 'crane_wind_sim', cwd: Path | None = None) -> None:
        """Start it with the test's environment (its ROS_DOMAIN_ID)."""
        super().__init__([sys.executable, '-m', module, *args], name=module, cwd=cwd or ROOT, stderr_apart=True)

    def stop(self, sig: int = signal.SIGINT, *, timeout: float = 20.0) -> tuple[int, str, str]:
        """Send sig (unless it ended), wait; return (exit code, stdout, stderr)."""
        if self.running:
            self.popen.send_signal(sig)
        return self.wait(timeout=timeout)

    def wait(self, *, timeout: float = 60.0) -> tuple[int, str, str]:
        """Wait for the exit; return (exit code, stdout, stderr)."""
        try:
            code = super().wait(timeout=timeout)
        except LaunchTimeout:
            self.kill()
            raise AssertionError(f'{self.args} did not end within {timeout:g} s:\n{self.stderr()}') from None
        return code, self.output(), self.stderr()


def matched(log: str, topic: str) -> int:
    """Return how many subscriptions the player's log last said a played topic is matched by (0 if none)."""
    counts = re.findall(rf' {re.escape(topic)}: matched by (\d+) subscriptions?$', log, flags=re.MULTILINE)
    return int(counts[-1]) if counts else 0


def run(args: list[str], *, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Run ``python -m crane_wind_sim ARGS`` to its end."""
    return subprocess.run(
        [sys.executable, '-m', 'crane_wind_sim', *args], cwd=ROOT, env=dict(os.environ),
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout, check=False,
    )
