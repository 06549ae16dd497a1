"""The package's executables: the simulator's main, and what the small ones share.

run_simulator() is the crane_sim executable (its executor in a thread of its own, parameter
files checked first); the wind publisher, the cycle publisher and the anti-sway controller run
their node through run_node().
"""

from __future__ import annotations

import gc
import signal
import sys
import threading
from collections.abc import Callable
from typing import TypeVar

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ..errors import ParameterError, one_line
from ..process import follow_parent, stop_signals

N = TypeVar('N', bound=Node)


def run_node(
    name: str,
    make: Callable[[], N],
    errors: tuple[type[BaseException], ...],
    args: list[str] | None = None,
    *,
    done: Callable[[N], bool] | None = None,
    finish: Callable[[N], object] | None = None,
) -> int:
    """Build a node and spin it until Ctrl-C or SIGTERM, or until done(node); return the exit code.

    Args:
        name: The executable's name, for its error line.
        make: Builds the node (after rclpy.init with the command line).
        errors: What make raises on bad parameters: printed as one line, exit 2.
        args: Command line (program name first); sys.argv if None, and then this process is the
            executable: it takes its parent's death as a SIGTERM (crane_wind_sim.process).
        done: Checked between callbacks: True ends the run (then finish(node), if given).
        finish: Called once done(node) is true, before the node is destroyed.

    Returns:
        0 after a clean stop, 2 if make raised one of errors.
    """
    argv = sys.argv if args is None else args
    if args is None:
        follow_parent()
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.ALL)
    if signal.SIGHUP in stop_signals() and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGHUP, lambda signum, frame: signal.raise_signal(signal.SIGINT))  # as Ctrl-C
    node = None
    try:
        try:
            node = make()
        except errors as exc:
            print(f'{name}: error: {one_line(exc)}', file=sys.stderr)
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


def param_files(argv: list[str]) -> list[str]:
    """Return the paths given with --params-file inside the --ros-args sections of argv."""
    files, inside, it = [], False, iter(argv)
    for arg in it:
        if arg == '--ros-args':
            inside = True
        elif arg == '--':
            inside = False
        elif inside and arg == '--params-file':
            path = next(it, None)
            if path is not None:
                files.append(path)
    return files


def run_simulator(args: list[str] | None = None) -> int:
    """Run the node until Ctrl-C or SIGTERM; return the exit code.

    The executor spins in a thread of its own and wakes only when something comes in; the main
    thread sleeps until SIGINT or SIGTERM (their handlers only set a flag), then shuts the
    executor down, which lets its callback in progress finish, and stops the loop's thread.

    Args:
        args: Command line (program name first), sys.argv if None (then, as run_node, the process
            dies with its parent); ROS arguments follow --ros-args.

    Returns:
        0 after a clean stop, 2 if the arguments or parameters are invalid.
    """
    from .. import config
    from .node import STOP_POLL_S, SWITCH_INTERVAL_S, CraneSimNode

    argv = sys.argv if args is None else args
    if args is None:
        follow_parent()
    prog = 'crane_sim'
    try:
        # Parameter files first: a one-line error naming file and parameter, not rcl's log.
        for path in param_files(argv):
            config.read_param_file(path)
    except ParameterError as exc:
        print(f'{prog}: error: {one_line(exc)}', file=sys.stderr)
        return 2
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda signum, frame: stop.set()) for sig in stop_signals()}
    node = None
    try:
        try:
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # noqa: BLE001 - rcl refuses malformed --ros-args with RCLError
            print(f'{prog}: error: {one_line(exc)}', file=sys.stderr)
            return 2
        extra = rclpy.utilities.remove_ros_args(argv)[1:]
        if extra:
            print(f'{prog}: error: unexpected arguments {extra!r} (parameters go after --ros-args)', file=sys.stderr)
            return 2
        try:
            node = CraneSimNode()
        except ParameterError as exc:
            print(f'{prog}: error: {one_line(exc)}', file=sys.stderr)
            return 2
        # The loop's thread waits for the GIL at most this long when a callback holds it; what
        # the set-up allocated is kept out of the collector's full passes (no long pauses).
        sys.setswitchinterval(SWITCH_INTERVAL_S)
        gc.freeze()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, name='crane_sim executor', daemon=True)
        spinner.start()
        while not stop.wait(STOP_POLL_S) and rclpy.ok() and spinner.is_alive():
            pass
        executor.shutdown()
        spinner.join(STOP_POLL_S * 10)
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)

