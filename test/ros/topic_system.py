"""ros2_control's JointStateTopicSystem, as a test client: what its read() and write() do, in Python.

The plugin (joint_state_topic_hardware_interface, Jazzy) is configured from the <ros2_control> block of
the URDF the controller manager gets on robot_description. This client is configured from the same
block, published by the node, and then does what the plugin's C++ does:

- on_init: commands are published on ``joint_commands_topic`` (default /robot_joint_commands) with
  ``rclcpp::QoS(1)`` (reliable, volatile, depth 1); states are taken from ``joint_states_topic``
  (default /robot_joint_states) with ``rclcpp::SensorDataQoS()`` (best effort, depth 5), keeping
  the latest message; ``trigger_joint_command_threshold`` defaults to 1e-5.
- read(): for each name of the latest message that is a joint of the block, each of position,
  velocity and effort that the message fills and that is finite at that index is set to the state
  interface ``<joint>/<field>``; setting one the block does not declare throws (the controller
  manager's handle map has no such key).
- write(): diff = sum over the joints' position, velocity and effort command interfaces of
  |state - command|; if diff <= threshold nothing is published. Else one JointState: every joint of
  the block in the block's order in ``name``, each array packed with the commands of the joints that
  declare that interface, in joint order, stamped now.

Command interfaces start at NaN, as ros2_control's handles do until a controller writes them; state
interfaces at their ``initial_value`` or NaN.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import JointState

PLUGIN = 'joint_state_topic_hardware_interface/JointStateTopicSystem'
FIELDS = ('position', 'velocity', 'effort')
DEFAULT_THRESHOLD = 1e-5


@dataclass
class Joint:
    """One <joint> of the block: its interfaces in the block's order."""

    name: str
    commands: list[str]
    states: list[str]
    initial: dict[str, float]


@dataclass
class Block:
    """The parts of a <ros2_control> block the plugin reads."""

    plugin: str
    params: dict[str, str]
    joints: list[Joint] = field(default_factory=list)

    @classmethod
    def from_urdf(cls, text: str) -> Block:
        """Return the (single) <ros2_control> block of a URDF."""
        (element,) = ET.fromstring(text).findall('ros2_control')
        hardware = element.find('hardware')
        assert hardware is not None, 'no <hardware> in <ros2_control>'
        block = cls(plugin=(hardware.findtext('plugin') or '').strip(),
                    params={p.get('name', ''): (p.text or '').strip() for p in hardware.findall('param')})
        for j in element.findall('joint'):
            initial = {}
            for s in j.findall('state_interface'):
                for p in s.findall('param'):
                    if p.get('name') == 'initial_value':
                        initial[s.get('name', '')] = float(p.text or 'nan')
            block.joints.append(Joint(j.get('name', ''), [c.get('name', '') for c in j.findall('command_interface')],
                                      [s.get('name', '') for s in j.findall('state_interface')], initial))
        return block


class TopicSystem:
    """The hardware interface's state, read() and write() over a probe node."""

    def __init__(self, node: Node, block: Block) -> None:
        """on_init: make the publisher and the subscription as the plugin does."""
        assert block.plugin == PLUGIN, block.plugin
        self.block = block
        self.threshold = float(block.params.get('trigger_joint_command_threshold', DEFAULT_THRESHOLD))
        self.state = {f'{j.name}/{s}': j.initial.get(s, math.nan) for j in block.joints for s in j.states}
        self.command = {f'{j.name}/{c}': math.nan for j in block.joints for c in j.commands}
        self.latest: JointState | None = None
        self.written = 0
        self.publisher = node.create_publisher(
            JointState, block.params.get('joint_commands_topic', '/robot_joint_commands'), QoSProfile(depth=1))
        self.subscription = node.create_subscription(
            JointState, block.params.get('joint_states_topic', '/robot_joint_states'), self._on_state,
            qos_profile_sensor_data)
        self._node = node

    def _on_state(self, msg: JointState) -> None:
        self.latest = msg

    def read(self) -> None:
        """Copy the latest joint_states into the state interfaces."""
        msg = self.latest
        if msg is None:
            return
        names = {j.name for j in self.block.joints}
        for i, name in enumerate(msg.name):
            if name not in names:
                continue
            for kind in FIELDS:
                values = getattr(msg, kind)
                if len(values) and math.isfinite(values[i]):
                    key = f'{name}/{kind}'
                    if key not in self.state:  # set_state on an undeclared interface
                        msg_ = f'state interface {key} is not declared, but joint_states carries it'
                        raise KeyError(msg_)
                    self.state[key] = float(values[i])

    def write(self) -> bool:
        """Publish the commands unless they are within the threshold of the states; tell whether sent."""
        diff = 0.0
        for j in self.block.joints:
            for c in j.commands:
                if c in FIELDS:
                    diff += abs(self.state[f'{j.name}/{c}'] - self.command[f'{j.name}/{c}'])
        if diff <= self.threshold:  # False for NaN: unset commands are sent
            return False
        msg = JointState()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        for j in self.block.joints:
            msg.name.append(j.name)
            for c in j.commands:
                if c in FIELDS:
                    getattr(msg, c).append(self.command[f'{j.name}/{c}'])
        self.publisher.publish(msg)
        self.written += 1
        return True
