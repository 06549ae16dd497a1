"""The baseline of node_bench: an rclpy node that only publishes one message per tick.

    python benchmarks/empty_node.py RATE_HZ

A steady-clock timer at RATE_HZ on rclpy's SingleThreadedExecutor, publishing a std_msgs/Float64
(the tick count) on `empty/tick` each call; SIGTERM ends it. Nothing else: what a Python ROS 2
node costs before it computes anything.
"""

from __future__ import annotations

import signal
import sys

import rclpy
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64


def main() -> None:
    """Run the node until SIGTERM or SIGINT."""
    rate = float(sys.argv[1])
    rclpy.init()
    node = Node('empty_node')
    publisher = node.create_publisher(Float64, 'empty/tick', 10)
    msg = Float64()

    def tick() -> None:
        msg.data += 1.0
        publisher.publish(msg)

    node.create_timer(1.0 / rate, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


if __name__ == '__main__':
    main()
