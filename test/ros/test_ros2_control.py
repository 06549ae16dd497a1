"""ros2_control's topic hardware interface drives the node from the URDF it publishes, with no user code.

The client (topic_system.py) does what JointStateTopicSystem's read() and write() do, configured
from the <ros2_control> block of robot_description; the node runs as its executable, in lockstep,
each ~/step a controller-manager cycle: read(), the controllers' commands, write(), step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from crane_wind_sim.bag import read_messages
from crane_wind_sim.bag.validate import format_report, validate
from crane_wind_sim.messages.urdf import HARDWARE_PLUGIN, TRIGGER_THRESHOLD
from crane_wind_sim.testing import crane_simulator

from .topic_system import DEFAULT_THRESHOLD, Block, TopicSystem

RUN_S = 30.0
CYCLE_TICKS = 2
"""Ticks per controller-manager cycle (50 Hz at the node's 100 Hz)."""
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def controllers(t: float) -> dict[str, float]:
    """The controllers' commands at sim time t: velocities for slew, telescope, luff; a winch position."""
    return {
        'slew/velocity': 0.1 if t < 12.0 else -0.05 if t < 24.0 else 0.0,
        'telescope/velocity': 0.1 if 4.0 <= t < 14.0 else 0.0,
        'luff/velocity': 0.02 if t < 10.0 else -0.02 if t < 16.0 else 0.0,
        'winch/position': 4.0 if t < 18.0 else 3.5,
    }


def _stamp_s(msg: object) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec  # type: ignore[attr-defined]


def _connect(sim: object) -> TopicSystem:
    """Take the URDF from robot_description and make the hardware interface of its block."""
    described: list[str] = []
    sim.probe.create_subscription(String, '/robot_description', lambda m: described.append(m.data), LATCHED)
    sim.wait_for(lambda: bool(described), what='the latched robot_description')
    block = Block.from_urdf(described[-1])
    system = TopicSystem(sim.probe, block)
    sim.wait_for(lambda: system.subscription.get_publisher_count() > 0
                 and system.publisher.get_subscription_count() > 0, what='the node on the block topics')
    return system


def _cycle(sim: object, system: TopicSystem) -> None:
    """One controller-manager cycle: read() the states of the last step, command, write(), step."""
    _cycle_with(sim, system, controllers(sim.time))


def _cycle_with(sim: object, system: TopicSystem, commands: dict[str, float]) -> None:
    if sim.time > 0.0:  # before the first step there are no joint_states (nor for the plugin at start)
        sim.wait_for(lambda: system.latest is not None and _stamp_s(system.latest) >= sim.time - 1e-9,
                     what=f'joint_states of t = {sim.time:.2f} s on the sensor-data subscription')
    system.read()
    system.command.update(commands)
    system.write()
    sim.step()


@pytest.mark.slow
def test_the_topic_hardware_interface_drives_the_node_from_its_urdf(tmp_path: Path) -> None:
    """30 s of mixed commands (three joints by velocity, the winch by position) through the plugin's
    packed arrays: every cycle written, no command refused, the velocities held without a dead-man
    stop, the winch at its targets, and the recording replays exactly. With the plugin's default
    threshold the same controllers stutter: the check sees it."""
    params = {'joints.winch.command_interface': 'position', 'wind.timeout': 0.0}
    with crane_simulator(params=params, steps_per_call=CYCLE_TICKS, process=True) as sim:
        system = _connect(sim)
        block = system.block
        assert block.plugin == HARDWARE_PLUGIN
        assert system.threshold == TRIGGER_THRESHOLD
        assert [(j.name, j.commands) for j in block.joints] == [
            ('slew', ['velocity']), ('telescope', ['velocity']), ('luff', ['velocity']), ('winch', ['position'])]
        assert all(j.states == ['position', 'velocity', 'effort'] for j in block.joints)
        assert block.joints[3].initial == {'position': 3.0}
        states = sim.output('joint_states')
        sim.wind(8.0)

        recording = sim.record(tmp_path / 'run')
        cycles = 0
        while sim.time < RUN_S:
            _cycle(sim, system)
            cycles += 1
        bag = recording.stop()
        assert system.written == cycles  # threshold -1: every cycle
        assert system.state['winch/effort'] > 1000.0 * 9.0  # read() took the tension

        # The contrast: the plugin's default threshold stops resending a velocity the joint
        # tracks, and the node's dead-man (commands.timeout 0.5 s) then stops the joint.
        system.threshold = DEFAULT_THRESHOLD
        written = system.written
        slew: list[float] = []

        def stuttered() -> bool:
            slew.append(states.latest.velocity[0])
            return any(abs(x - 0.1) < 1e-12 for x in slew) and slew[-1] < 0.1 - 1e-6

        start = sim.time
        while not stuttered():
            assert sim.time < start + 5.0, 'no dead-man stop within 5 s with the default threshold'
            _cycle_with(sim, system, {**controllers(RUN_S), 'slew/velocity': 0.1})
        assert system.written - written < (sim.time - start) * 50.0  # cycles went by unwritten
        assert sim.process is not None
        stderr = sim.process.stderr()

    assert 'bad message' not in stderr, stderr
    report = validate(bag)
    text = format_report(report)
    assert report.time_base == 'applied' and report.reproduced and report.passed, text
    position = next(q for q in report.quantities if q.name == 'position')
    assert position.samples > 1000 and position.max <= 1e-9, text

    # The joints followed: the recorded joint states at the commands, held without a stop.
    js = [m.msg for m in read_messages(bag, topics={'/joint_states': 'sensor_msgs/msg/JointState'})]
    t = np.array([_stamp_s(m) for m in js])
    pos = np.array([m.position for m in js])
    vel = np.array([m.velocity for m in js])
    slew_up = (t > 0.1 / 0.4 + 0.1) & (t < 12.0)  # after the ramp (0.1 rad/s at 0.4 rad/s^2)
    assert slew_up.sum() > 1000
    np.testing.assert_allclose(vel[slew_up, 0], 0.1, atol=1e-12)
    tele = (t > 4.0 + 0.5 + 0.1) & (t < 14.0)
    np.testing.assert_allclose(vel[tele, 1], 0.1, atol=1e-12)
    luff = (t > 0.4 + 0.1) & (t < 10.0)
    np.testing.assert_allclose(vel[luff, 2], 0.02, atol=1e-12)
    at_four = (t > 10.0) & (t < 18.0)
    np.testing.assert_allclose(pos[at_four, 3], 4.0, atol=1e-6)
    np.testing.assert_allclose(pos[t > 25.0, 3], 3.5, atol=1e-6)
