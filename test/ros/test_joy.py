"""The operator's joystick over DDS: sensor_msgs/Joy on joy, mapped by joy.*, held by the dead-man
button, commands the joints as ~/applied/joint_commands says."""

from __future__ import annotations

import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from crane_wind_sim import config
from crane_wind_sim.core import JOINT_NAMES
from crane_wind_sim.messages import interface

from .support import BEST_EFFORT, running, step

LATCHED = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
PARAMS = {'lockstep': True, 'joy.enable_button': 4, 'joy.slew.axis': 0, 'joy.slew.scale': 0.3,
          'joy.winch.axis': 3, 'joy.winch.scale': -0.3}
T = interface.TYPESTORE.types


def _joy(axes: list[float], buttons: list[int]) -> object:
    return T['sensor_msgs/msg/Joy'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
        axes=np.array(axes, dtype=np.float32), buttons=np.array(buttons, dtype=np.int32))


def test_a_held_joystick_commands_the_joints_and_a_bad_one_is_named(ros_domain_id: int) -> None:
    """Held: slew at axis x scale, the winch reversed; let go: 0; too few axes: counted, named."""
    applied = interface.resolve(interface.APPLIED['joint_commands'].name, node=config.NODE_NAME)
    with running(PARAMS, ros_domain_id) as h:
        h.listen(applied, 'sensor_msgs/msg/JointState', LATCHED)
        counts = h.node.counts

        def send(msg: object) -> None:
            before = counts()['joy'].received
            h.publish('/joy', msg, BEST_EFFORT)
            h.wait_for(lambda: counts()['joy'].received > before, what='the node to receive joy')

        send(_joy([0.5, 0.0, 0.0, -1.0], [0, 0, 0, 0, 1]))
        step(h, 2)
        velocity = dict(zip(JOINT_NAMES, h.node.simulation.applied().velocity))
        assert (velocity['slew'], velocity['winch']) == (0.15, 0.3)
        h.wait_for(lambda: any(m.velocity[0] == 0.15 for m in h.received[applied].messages),
                what='the joystick command under ~/applied/joint_commands')
        send(_joy([0.5, 0.0, 0.0, -1.0], [0, 0, 0, 0, 0]))
        step(h, 1)
        velocity = dict(zip(JOINT_NAMES, h.node.simulation.applied().velocity))
        assert (velocity['slew'], velocity['winch']) == (0.0, 0.0)
        send(_joy([0.5], [0, 0, 0, 0, 1]))
        step(h, 1)
        assert counts()['joy'].bad == 1
        assert counts()['joy'].last_error == 'joy has 1 axes but joy.winch.axis is 3'
