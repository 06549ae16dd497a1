"""Tests of the working-cycle publisher: its commands as data, the node on /clock, the executable."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from crane_wind_sim import config
from crane_wind_sim.control import Move, cycle_velocities
from crane_wind_sim.core import ParameterError, Simulation
from crane_wind_sim.messages import interface
from crane_wind_sim.resources import share_path
from crane_wind_sim.ros.cycle_publisher import (
    CyclePublisher,
    command_at,
    command_schedule,
    make_moves,
    slew_move,
)
from crane_wind_sim.ros.launch import wait_for
from crane_wind_sim.scenarios import offline
from crane_wind_sim.stamps import NS_PER_S as S
from crane_wind_sim.stamps import stamp_ns

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def test_the_default_schedule_is_the_papers_cycle() -> None:
    """20 Hz commands of all four joints, the paper's velocities, zeros at the end, NaN positions."""
    schedule = list(command_schedule())
    assert len(schedule) == 40 * 20 + 1
    times = [t for t, _, _ in schedule]
    assert times[:3] == [0, 50_000_000, 100_000_000] and times[-1] == 40 * S
    for t, topic, msg in schedule:
        assert topic == '/joint_commands'
        assert list(msg.name) == ['slew', 'telescope', 'luff', 'winch']
        assert np.isnan(msg.position).all()
        assert list(msg.velocity) == cycle_velocities(t / S)
        assert stamp_ns(msg.header.stamp) == t
    assert list(schedule[-1][2].velocity) == [0.0] * 4


def test_moves_name_only_their_joints_and_scale() -> None:
    """A cycle of the slew alone commands the slew alone; speed_scale multiplies every speed."""
    moves = make_moves(['slew'], [1.0], [3.0], [0.1], speed_scale=-2.0)
    assert moves == (Move('slew', 1.0, 3.0, -0.2),)
    assert list(command_at(moves, 0.5).velocity) == [0.0]
    assert list(command_at(moves, 1.0).name) == ['slew']
    assert list(command_at(moves, 1.0).velocity) == [-0.2]
    assert list(command_at(moves, 2.6).velocity) == [0.0]  # braking: the last ramp before the end


@pytest.mark.parametrize(('args', 'match'), [
    ((['slew'], [0.0, 1.0], [1.0], [0.1]), 'same length, got 1, 2, 1, 1'),
    (([], [], [], []), 'at least one move'),
    ((['boom'], [0.0], [1.0], [0.1]), "unknown joint 'boom'"),
    ((['slew'], [2.0], [1.0], [0.1]), 'needs 0 <= start < end, got start 2.0 s, end 1.0 s'),
    ((['luff'], [0.0], [1.0], [math.nan]), 'must be finite'),
])
def test_bad_moves_are_refused(args: tuple, match: str) -> None:
    """Mismatched arrays, unknown joints, backwards or non-finite moves name what is wrong."""
    with pytest.raises(ParameterError, match=match):
        make_moves(*args)


def test_slew_move_turns_the_crane_by_the_angle() -> None:
    """Offline, the 20 Hz commands of slew_move(90 deg) turn the slew by 90 deg, at rest at the end."""
    move = slew_move(math.pi / 2, 0.2, start=0.5)
    values = config.resolve([share_path('msg_config', 'paper_crane.yaml')])
    sim = Simulation(config.to_sim_params(values))
    inputs = [offline.InputMessage(t, 'joint_commands', m) for t, _, m in command_schedule([move])]
    start = sim.snapshot().joint_positions[0]
    offline.run(sim, inputs, duration_ns=round((move.end + 0.5) * S), on_tick=lambda s: None)
    snap = sim.snapshot()
    # The step is sampled at 20 Hz: it lasts up to one period (0.05 s x 0.2 rad/s) longer.
    assert snap.joint_positions[0] - start == pytest.approx(math.pi / 2, abs=0.2 * 0.05)
    assert snap.joint_velocities[0] == 0.0
    with pytest.raises(ParameterError, match='non-zero angle and a positive speed'):
        slew_move(0.0, 0.2)


class _Graph:
    """A cycle publisher on sim time and a probe that drives /clock and listens, one executor."""

    def __init__(self, **params: object) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        overrides = [Parameter('use_sim_time', value=True)] + [Parameter(k, value=v) for k, v in params.items()]
        self.node = CyclePublisher(context=self.ctx, parameter_overrides=overrides)
        self.probe = Node('probe', context=self.ctx)
        self.got: list[bytes] = []
        self.probe.create_subscription(JointState, '/joint_commands', self.got.append, RELIABLE, raw=True)
        self.clock = self.probe.create_publisher(Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        for n in (self.node, self.probe):
            self.executor.add_node(n)

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.01)

    def until(self, condition, what: str) -> None:
        wait_for(condition, self.spin, timeout=10.0, what=what)

    def tick(self, time_ns: int) -> None:
        """Publish /clock = time_ns and spin until the node's clock has it."""
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(time_ns, S)
        self.clock.publish(msg)
        self.until(lambda: self.node.get_clock().now().nanoseconds == time_ns, f'the clock at {time_ns} ns')
        for _ in range(3):
            self.spin()

    def messages(self) -> list:
        return [interface.deserialize(b, 'sensor_msgs/msg/JointState') for b in self.got]

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def test_the_node_follows_sim_time_from_its_start_time() -> None:
    """On /clock: nothing before start_time, the moves' velocities after, final zeros, then done."""
    g = _Graph(joints=['slew', 'winch'], starts=[0.0, 0.5], ends=[1.0, 1.5], speeds=[0.2, -0.1],
               start_time=2.0, rate_hz=10.0, ramp=0.2)
    try:
        g.until(lambda: g.clock.get_subscription_count() > 0 and g.probe.count_publishers('/joint_commands') > 0,
                'the graph')
        for t in np.arange(1.0, 4.01, 0.05):
            g.tick(round(t * S))
        g.until(lambda: g.node.done, 'the end of the cycle')
        msgs = g.messages()
        stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs]
        assert stamps[0] == pytest.approx(2.0)
        assert all(list(m.name) == ['slew', 'winch'] for m in msgs)
        by_time = {round(s, 2): list(m.velocity) for s, m in zip(stamps, msgs, strict=True)}
        assert by_time[2.0] == [0.2, 0.0]
        assert by_time[2.5] == [0.2, -0.1]
        assert by_time[2.8] == [0.0, -0.1]  # the slew brakes in the last 0.2 s of its move
        assert by_time[3.5] == [0.0, 0.0]  # the end: zeros, once
        assert max(by_time) == 3.5
        assert g.node.sent == len(msgs)
    finally:
        g.close()


def test_start_on_request_waits_for_the_clock_and_the_call() -> None:
    """~/start is refused before /clock, starts the cycle at the call's time, then is refused again."""
    g = _Graph(start_on_request=True, loop=True)
    try:
        client = g.probe.create_client(Trigger, '/cycle_publisher/start')
        g.until(client.service_is_ready, 'the service')

        def call() -> Trigger.Response:
            future = client.call_async(Trigger.Request())
            g.until(future.done, 'the answer')
            return future.result()

        assert call().message == 'no /clock yet'
        g.tick(5 * S)
        assert not g.got
        response = call()
        assert response.success and response.message == 'started at t = 5.000 s'
        assert call().message == 'already started'
        g.tick(5 * S + 100_000_000)
        g.until(lambda: len(g.got) >= 1, 'a command')
        assert list(g.messages()[-1].velocity) == [0.2, 0.0, 0.0, 0.0]
        g.tick(46 * S)  # looped: 41 s into the cycle is 1 s into the next pass
        g.until(lambda: list(g.messages()[-1].velocity) == [0.2, 0.0, 0.0, 0.0] and
                g.messages()[-1].header.stamp.sec == 46, 'the second pass')
        assert not g.node.done
    finally:
        g.close()


def test_the_executable_runs_a_cycle_and_exits() -> None:
    """cycle_publisher on wall time sends a 1 s cycle and exits 0; bad parameters exit 2 on one line."""
    run = [sys.executable, '-m', 'crane_wind_sim.ros.cycle_publisher', '--ros-args']
    done = subprocess.run(
        [*run, '-p', 'joints:=[telescope]', '-p', 'starts:=[0.0]', '-p', 'ends:=[1.0]', '-p', 'speeds:=[0.1]'],
        capture_output=True, text=True, timeout=60, check=False,
    )
    assert done.returncode == 0, done.stderr
    assert 'cycle done' in done.stderr
    bad = subprocess.run([*run, '-p', 'joints:=[boom]', '-p', 'starts:=[0.0]', '-p', 'ends:=[1.0]',
                          '-p', 'speeds:=[0.1]'], capture_output=True, text=True, timeout=60, check=False)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines()[-1] == "cycle_publisher: error: unknown joint 'boom' in joints (known: slew, telescope, luff, winch)"
    wrong_type = subprocess.run([*run, '-p', 'rate_hz:=20'], capture_output=True, text=True, timeout=60, check=False)
    assert wrong_type.returncode == 2, wrong_type.stderr
