"""The package's executables: the simulator's main, and what the small ones share.

run_simulator() is the crane_sim executable (its executor in a thread of its own, parameter
files checked first); the wind publisher, the cycle publisher and the anti-sway controller run
their node through run_node() and declare their parameters from a table of config.ParamSpec
(declare()). All four read their command line as ROS tools do (command_line()): --help or -h
prints the usage, the parameters with their defaults, the topics and the reference page, and
exits 0 before ROS starts; any other argument outside --ros-args ends them with exit 2. The small
ones warn of a parameter given for them that they do not declare (the simulator refuses it).
"""

from __future__ import annotations

import gc
import shlex
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from typing import Any, NamedTuple, TypeVar

import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .. import config, precompile
from ..errors import ParameterError, one_line
from ..process import follow_parent, stop_signals

N = TypeVar('N', bound=Node)

SWITCH_INTERVAL_S = 0.0002
"""The simulator's GIL switch interval, s: the longest its loop waits for a busy callback."""
STOP_POLL_S = 0.5
"""Longest wait of the main thread between looks at ROS and the executor, s (a signal wakes it)."""


class Usage(NamedTuple):
    """What an executable's --help tells."""

    prog: str
    summary: str
    """One sentence: what the executable does."""
    parameters: Sequence[config.ParamSpec]
    """The parameters its node declares (the table it declares them from)."""
    topics: Sequence[tuple[str, str, str]]
    """(direction: 'in', 'out', ..., topic, message type) of the topics it uses."""
    doc: str
    """The reference page, relative to the source tree (docs/...)."""


def _yaml(value: Any) -> str:
    """Return a parameter value as it is written after -p NAME:= (YAML, as ROS reads it)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_yaml(v) for v in value) + ']'
    return repr(value)  # a string quoted; a double with its decimal point


def help_text(usage: Usage) -> str:
    """Return the --help text of an executable: usage, parameters, topics and reference page."""
    lines = [
        f'usage: {usage.prog} [-h] [--ros-args [-p NAME:=VALUE]... [--params-file FILE]... [-r FROM:=TO]...]',
        '',
        usage.summary,
        '',
        'ROS parameters (after --ros-args; YAML values: a double has a decimal point, NaN and',
        'infinities are .nan, .inf, -.inf; "fixed": read-only after start):',
    ]
    for spec in usage.parameters:
        fixed = ', fixed' if spec.read_only else ''
        lines.append(f'  {spec.name} = {_yaml(spec.default)}  ({spec.kind}{fixed})')
        lines.append(f'      {spec.description}')
    if usage.topics:
        lines += ['', 'Topics (relative to the namespace):']
        width = max(len(d) for d, _, _ in usage.topics)
        name_width = max(len(t) for _, t, _ in usage.topics)
        lines += [f'  {d:<{width}}  {t:<{name_width}}  {m.replace("/msg/", "/")}' for d, t, m in usage.topics]
    lines += ['', f'Reference: {usage.doc} (in the crane_wind_sim sources)']
    return '\n'.join(lines)


def command_line(usage: Callable[[], Usage], args: list[str] | None) -> int | None:
    """Read an executable's own arguments (those outside --ros-args); return an exit code, or None to go on.

    --help or -h prints help_text(usage()) and gives 0; any other argument prints one line on
    stderr and gives 2. Neither starts ROS. Malformed --ros-args are left to rclpy.init.

    Args:
        usage: Makes the executable's Usage (called only for --help or an error line).
        args: Command line (program name first), sys.argv if None.
    """
    argv = sys.argv if args is None else args
    try:
        extra = rclpy.utilities.remove_ros_args(argv)[1:]
    except Exception:  # noqa: BLE001 - rcl refuses malformed --ros-args; rclpy.init reports it
        return None
    if '-h' in extra or '--help' in extra:
        print(help_text(usage()))
        return 0
    if extra:
        prog = usage().prog
        print(f'{prog}: error: unexpected argument(s) {shlex.join(extra)} (ROS parameters go after --ros-args)',
              file=sys.stderr)
        return 2
    return None


def declare(node: Node, specs: Sequence[config.ParamSpec]) -> dict[str, Any]:
    """Declare a small node's parameters from their specs; return their values by name.

    Raises:
        ParameterError: A value given for one is of another type (the message hints at its spelling).
    """
    from .parameters import descriptor  # the simulator's module: loaded by the small nodes only

    values = {}
    for spec in specs:
        try:
            values[spec.name] = node.declare_parameter(spec.name, spec.default, descriptor(spec)).value
        except InvalidParameterTypeException:
            given = node._parameter_overrides[spec.name].value  # noqa: SLF001 - what was given for it
            raise ParameterError(config.wrong_type(spec.name, spec.kind, given)) from None
    return values


def warn_unknown(node: Node) -> list[str]:
    """Log a warning for each parameter given for the node (command line, parameter files) that it does not declare.

    Returns:
        Their names, sorted.
    """
    declared = node.list_parameters([], 0).names
    unknown = sorted(n for n in node._parameter_overrides if not node.has_parameter(n))  # noqa: SLF001
    for name in unknown:
        node.get_logger().warning(f'unknown parameter {name!r} ignored{config.did_you_mean(name, declared)}')
    return unknown


def run_node(
    name: str,
    make: Callable[[], N],
    errors: tuple[type[BaseException], ...],
    args: list[str] | None = None,
    *,
    done: Callable[[N], bool] | None = None,
    finish: Callable[[N], object] | None = None,
    usage: Callable[[], Usage],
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
        usage: Makes what --help prints (command_line()).

    Returns:
        0 after a clean stop or --help, 2 if make raised one of errors or on a stray argument.
    """
    code = command_line(usage, args)
    if code is not None:
        return code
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
        warn_unknown(node)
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
    from .node import CraneSimNode

    argv = sys.argv if args is None else args
    if args is None:
        follow_parent()
    prog = 'crane_sim'
    code = command_line(simulator_usage, argv)
    if code is not None:
        return code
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
        # Building the node and its first tick compile the core if the cache lacks it: say so.
        log = rclpy.logging.get_logger(config.NODE_NAME)
        try:
            with precompile.noticing(log.info) as elapsed:
                node = CraneSimNode()
                precompile.warm()
        except ParameterError as exc:
            print(f'{prog}: error: {one_line(exc)}', file=sys.stderr)
            return 2
        if elapsed() > precompile.NOTICE_S:
            log.info(f'compiled the core in {elapsed():.1f} s')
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


def simulator_usage() -> Usage:
    """Return what crane_sim --help tells: config.PARAMETERS and the topics of crane_wind_sim.messages.interface."""
    from ..messages import interface, markers

    groups: tuple[tuple[str, Iterable[interface.Topic | interface.Output]], ...] = (
        ('in', interface.INPUTS.values()),
        ('out', [*interface.OUTPUTS.values(), markers.TOPIC, *interface.STABILITY_OUTPUTS.values(),
                 *interface.HOOK_OUTPUTS.values()]),
        ('applied', interface.APPLIED.values()))
    return Usage(
        'crane_sim',
        f'The crane simulator: the crane and its load under wind, live (node name {config.NODE_NAME}).',
        config.PARAMETERS,
        [(d, t.name, t.msgtype) for d, topics in groups for t in topics],
        'docs/interface.md',
    )


if __name__ == '__main__':  # python -m crane_wind_sim.ros.executable: the crane_sim executable
    raise SystemExit(run_simulator())
