"""Harnesses shared by the node's tests: the kit's probe with the node in-process, and the executable over DDS."""

from __future__ import annotations

import math
import os
import signal
import subprocess
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from crane_wind_sim.ros.launch import Launched, LaunchTimeout
from crane_wind_sim.ros.node import CraneSimNode
from crane_wind_sim.testing import Probe, Received, node_command

ROOT = Path(__file__).resolve().parents[2]
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE_WIND = {
    'qos_overrides./wind/speed.subscription.reliability': 'reliable',
    'qos_overrides./wind/velocity.subscription.reliability': 'reliable',
}
"""Overrides that make the wind subscriptions reliable, so that lockstep tests lose nothing."""
STARTUP_S = 60.0
"""How long listen() waits for a publisher by default: a node in a subprocess may be starting."""


def ros_args(params: Mapping[str, Any]) -> list[str]:
    """Return --ros-args -p name:=value ... for a parameter mapping."""
    out = ['--ros-args']
    for name, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else repr(value) if isinstance(value, str) else str(value)
        out += ['-p', f'{name}:={text}']
    return out


class Harness(Probe):
    """The kit's probe (node 'probe', 10 s waits), with the node under test in-process beside it.

    node is the CraneSimNode built with params as overrides on the probe's context and spun by
    its executor, or None (the node under test runs elsewhere).
    """

    def __init__(self, domain_id: int, params: Mapping[str, Any] | None = None) -> None:
        """Start the probe on domain_id, and the node if params are given."""
        super().__init__(domain_id=domain_id, name='probe', timeout=10.0, parameter_services=True)
        self.node: Any = None
        if params is not None:
            try:
                self.node = CraneSimNode(context=self.context, parameter_overrides=overrides(params))
            except BaseException:
                self.close()
                raise
            self.add_node(self.node, own=True)

    def listen(self, topic: str, msgtype: str, qos: QoSProfile | None = None, *, wait: bool = True,
               timeout: float | None = None) -> Received:
        """Subscribe as the kit does (once, raw), waiting up to STARTUP_S by default for a publisher."""
        return super().listen(topic, msgtype, qos, wait=wait, timeout=timeout or STARTUP_S)


def overrides(params: Mapping[str, Any]) -> list[Parameter]:
    """Return rclpy parameter overrides of a mapping."""
    return [Parameter(name, value=value) for name, value in params.items()]


@contextmanager
def probing(domain_id: int) -> Iterator[Harness]:
    """Yield a harness with only the probe (the node under test runs elsewhere)."""
    with Harness(domain_id) as h:
        yield h


@contextmanager
def running(params: Mapping[str, Any], domain_id: int) -> Iterator[Harness]:
    """Yield a harness with the node built in-process with params as overrides."""
    with Harness(domain_id, params) as h:
        yield h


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


def all_finite(box: Received) -> bool:
    """Return whether every number of every message received is finite."""
    return all(math.isfinite(v) for msg in box.messages for v in numbers(msg))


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
    h.wait_for(lambda: h.node.counts()[key].received > before, what=f'the node to receive {key}')


def step(h: Harness, n: int = 1) -> list[Any]:
    """Call ~/step n times; return the responses."""
    return [h.trigger('~/step') for _ in range(n)]


def write_received(h: Harness, bag: Path, topics: Iterable[tuple[str, str]]) -> Path:
    """Write what h received on each (topic, type) into a bag (raw, log time the message's index); return it.

    Enough for validate of a lockstep run: the applied streams and the outputs as the node sent them.
    """
    from crane_wind_sim.bag import BagWriter

    topics = list(topics)
    with BagWriter(bag) as writer:
        for name, kind in topics:
            writer.add_topic(name, kind)
        for name, _ in topics:
            for i, data in enumerate(h.received[name].raw):
                writer.write_raw(name, i, data)
    return bag
