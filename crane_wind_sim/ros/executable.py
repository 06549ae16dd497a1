"""What the package's small executables share: run one node until Ctrl-C, SIGTERM or it is done.

The simulator node has its own main() (its loop thread, parameter files checked first); the
wind publisher, the cycle publisher and the anti-sway controller run through run_node().
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TypeVar

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

N = TypeVar('N', bound=Node)


def run_node(
    name: str,
    make: Callable[[], N],
    errors: tuple[type[BaseException], ...],
    args: list[str] | None = None,
    *,
    done: Callable[[N], bool] | None = None,
    finish: Callable[[N], None] | None = None,
) -> int:
    """Build a node and spin it until Ctrl-C or SIGTERM, or until done(node); return the exit code.

    Args:
        name: The executable's name, for its error line.
        make: Builds the node (after rclpy.init with the command line).
        errors: What make raises on bad parameters: printed as one line, exit 2.
        args: Command line (program name first), sys.argv if None.
        done: Checked between callbacks: True ends the run (then finish(node), if given).
        finish: Called once done(node) is true, before the node is destroyed.

    Returns:
        0 after a clean stop, 2 if make raised one of errors.
    """
    argv = sys.argv if args is None else args
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.ALL)
    node = None
    try:
        try:
            node = make()
        except errors as exc:
            print(f'{name}: error: {" ".join(str(exc).split())}', file=sys.stderr)
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            if done is None:
                executor.spin()
            else:
                while rclpy.ok() and not done(node):
                    executor.spin_once(timeout_sec=0.1)
                if finish is not None and done(node):
                    finish(node)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
