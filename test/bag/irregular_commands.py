"""A controller stand-in: joint commands at irregular times from a process of its own.

``python -m test.bag.irregular_commands --seed N --count K [--wind-speed]`` publishes K
joint_commands (a slew or luff velocity, or a winch position target) with random gaps of 5 to
150 ms; with --wind-speed it also sends random wind/speed readings (a second anemometer source
beside the played one). It waits until the node and the recorder are matched (exit 1 after
30 s) and exits once they acknowledged every message.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64


def main() -> None:
    """Publish the commands; see the module doc."""
    parser = argparse.ArgumentParser()
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--count', type=int, default=60)
    parser.add_argument('--wind-speed', action='store_true')
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    rclpy.init()
    node = Node('irregular_commands')
    commands = node.create_publisher(JointState, 'joint_commands', QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    speed = node.create_publisher(Float64, 'wind/speed', QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    deadline = time.monotonic() + 30.0
    while commands.get_subscription_count() < 2 or (args.wind_speed and speed.get_subscription_count() < 2):
        if time.monotonic() > deadline:  # the node and the recorder, as the publishers see them
            sys.exit('irregular_commands: the node and the recorder not matched within 30 s')
        time.sleep(0.05)
    for _ in range(args.count):
        msg = JointState()
        kind = rng.integers(3)
        if kind == 0:
            msg.name, msg.velocity, msg.position = ['slew'], [float(rng.uniform(-0.5, 0.5))], [float('nan')]
        elif kind == 1:
            msg.name, msg.velocity, msg.position = ['luff'], [float(rng.uniform(-0.03, 0.03))], [float('nan')]
        else:
            msg.name, msg.velocity, msg.position = ['winch'], [float('nan')], [float(rng.uniform(2.5, 3.5))]
        commands.publish(msg)
        if args.wind_speed and rng.random() < 0.5:
            speed.publish(Float64(data=float(rng.uniform(0.0, 15.0))))
        time.sleep(float(rng.uniform(0.005, 0.15)))
    for publisher in (commands, speed):  # reliable delivery finished before the publishers go
        publisher.wait_for_all_acked(Duration(seconds=10))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
