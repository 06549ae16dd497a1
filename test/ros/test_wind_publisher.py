"""Tests of the wind_publisher node over real DDS: in-process (wall and sim time), then as a process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from crane_wind_sim.core import ParameterError
from crane_wind_sim.ros.launch import wait_for
from crane_wind_sim.ros.wind_publisher import WindPublisher
from crane_wind_sim.scenarios.wind_spec import parse_wind_spec
from crane_wind_sim.stamps import NS_PER_S as S
from crane_wind_sim.stamps import stamp_ns

BEST_EFFORT = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)


@contextmanager
def _graph(source: str, *, sim_time: bool = False) -> Iterator[tuple[WindPublisher, Node, SingleThreadedExecutor]]:
    """Yield the publisher and a probe node in their own context, spun by one executor."""
    ctx = Context()
    rclpy.init(context=ctx)
    nodes: list[Node] = []
    executor = SingleThreadedExecutor(context=ctx)
    try:
        overrides = [Parameter('source', value=source), Parameter('use_sim_time', value=sim_time)]
        pub = WindPublisher(context=ctx, parameter_overrides=overrides)
        probe = Node('probe', context=ctx)
        nodes += [pub, probe]
        for n in nodes:
            executor.add_node(n)
        yield pub, probe, executor
    finally:
        executor.shutdown()
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _listen(probe: Node, cls: Any, topic: str) -> list[Any]:
    box: list[Any] = []
    probe.create_subscription(cls, topic, box.append, BEST_EFFORT)
    return box


def _ns(stamp: Any) -> int:
    return stamp_ns(stamp)


def test_publishes_the_source_in_wall_time() -> None:
    """On wall time each wind/velocity is the source at its stamp less the start; wind/speed its speed."""
    spec = 'ramp:initial=1,final=5.3,duration=12,topic=both,rate=50,from_deg=90'
    with _graph(spec) as (pub, probe, executor):
        velocities = _listen(probe, Vector3Stamped, '/wind/velocity')
        speeds = _listen(probe, Float64, '/wind/speed')
        wait_for(lambda: len(velocities) >= 10 and len(speeds) >= 10, lambda: executor.spin_once(timeout_sec=0.05),
               timeout=15.0, what='10 wind messages of each kind')
    source = parse_wind_spec(spec)
    for m in velocities:
        t = pub.source_time_ns(_ns(m.header.stamp)) * 1e-9
        assert t >= 0.0 and m.header.frame_id == 'world'
        assert (m.vector.x, m.vector.y, m.vector.z) == tuple(source.world(t)[0])
        assert m.vector.x < 0.0  # from the east: towards -X
    xs = {-m.vector.x for m in velocities}
    assert all(any(abs(s.data - x) < 1e-12 for x in xs) for s in speeds[: len(speeds) // 2])
    assert [s.data for s in speeds] == sorted(s.data for s in speeds)  # a rising ramp


def test_publishes_the_source_in_sim_time() -> None:
    """With use_sim_time the source's t is the /clock time: values and stamps follow the published clock."""
    spec = 'eog:mean=10,gust=6,start=1,rate=50'
    with _graph(spec, sim_time=True) as (_pub, probe, executor):
        velocities = _listen(probe, Vector3Stamped, '/wind/velocity')
        clock = probe.create_publisher(Clock, '/clock', 10)
        sent: list[int] = []

        def tick() -> None:
            t = S + 100_000_000 * len(sent)  # 1.0, 1.1, 1.2 ... s
            sent.append(t)
            clock.publish(Clock(clock=rclpy.time.Time(nanoseconds=t).to_msg()))
            executor.spin_once(timeout_sec=0.02)

        wait_for(lambda: sum(_ns(m.header.stamp) > 0 for m in velocities) >= 5, tick, timeout=15.0,
               what='5 wind messages in sim time')
    source = parse_wind_spec(spec)
    stamped = [m for m in velocities if _ns(m.header.stamp) > 0]
    for m in stamped:
        t = _ns(m.header.stamp)
        assert t in sent
        assert (m.vector.x, m.vector.y, m.vector.z) == tuple(source.world(t * 1e-9)[0])
    assert len({_ns(m.header.stamp) for m in stamped}) >= 3  # it followed the clock


def test_bad_source_is_refused() -> None:
    """A bad spec fails the node's construction, naming the problem."""
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        with pytest.raises(ParameterError, match="unknown kind 'breeze'"):
            WindPublisher(context=ctx, parameter_overrides=[Parameter('source', value='breeze:speed=1')])
    finally:
        rclpy.try_shutdown(context=ctx)


def _command(source: str) -> list[str]:
    return [sys.executable, '-m', 'crane_wind_sim.ros.wind_publisher', '--ros-args', '-p', f'source:={source}']


def test_executable_publishes_and_stops_on_sigint() -> None:
    """The executable publishes over DDS to another process's subscriber and exits 0 on Ctrl-C."""
    proc = subprocess.Popen(_command('constant:speed=7.5,topic=speed,rate=20'), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    ctx = Context()
    rclpy.init(context=ctx)
    probe = Node('probe', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(probe)
    try:
        speeds = _listen(probe, Float64, '/wind/speed')
        wait_for(lambda: len(speeds) >= 3, lambda: executor.spin_once(timeout_sec=0.1), timeout=30.0,
               what='wind/speed from the executable')
        assert {m.data for m in speeds} == {7.5}
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.try_shutdown(context=ctx)
        proc.send_signal(signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=20.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
    assert proc.returncode == 0, err


def test_executable_refuses_a_bad_source() -> None:
    """A bad spec ends the executable with exit 2 and one error line."""
    result = subprocess.run(_command('eog:mean=10'), capture_output=True, text=True, timeout=60.0, check=False)
    assert result.returncode == 2
    assert 'wind_publisher: error:' in result.stderr and 'eog needs gust=' in result.stderr
