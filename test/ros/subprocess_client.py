"""What the clients that run in a process of their own (standard_client.py, trajectory_client.py) share:
a spin with a deadline, and the run that prints their answers as one JSON line."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.node import Node

TIMEOUT_S = 60.0


def until(node: Node, condition: Callable[[], Any], what: str, timeout: float = TIMEOUT_S) -> None:
    """Spin node until condition() holds; print {"timeout": what} and exit 3 after timeout s."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            print(json.dumps({'timeout': what}))
            sys.exit(3)
        rclpy.spin_once(node, timeout_sec=0.01)


def run(make: Callable[[], Any], scenario: Callable[[Any], dict[str, Any]]) -> int:
    """rclpy up, scenario(make()) with the client's node destroyed after it; print its answers as JSON."""
    rclpy.init()
    client = make()
    try:
        out = scenario(client)
    finally:
        client.node.destroy_node()
        rclpy.shutdown()
    print(json.dumps(out))
    return 0
