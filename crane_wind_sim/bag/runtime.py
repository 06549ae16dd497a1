"""What the ROS commands (record, play) share: message classes, stop signals, progress lines."""

from __future__ import annotations

import importlib
import signal
import sys
import threading
from typing import Any

from ..errors import BagError
from ..process import stop_signals

PROG = 'crane-wind-sim'


def message_class(msgtype: str) -> Any:
    """Return the rclpy message class of a type name such as ``std_msgs/msg/Float64``.

    Raises:
        BagError: The type's Python package is not installed.

    """
    package, _, name = msgtype.rpartition('/')
    try:
        return getattr(importlib.import_module(package.replace('/', '.')), name)
    except (ImportError, AttributeError, ValueError):
        msg = f'message type {msgtype!r} is not installed for rclpy'
        raise BagError(msg) from None


def install_stop_signals(stop: threading.Event) -> dict[int, Any]:
    """Make SIGINT, SIGTERM and SIGHUP set stop (from the main thread only); return the old handlers.

    SIGHUP stays ignored under nohup (crane_wind_sim.process.stop_signals).
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, lambda *_: stop.set()) for sig in stop_signals()}


def restore_signals(previous: dict[int, Any]) -> None:
    """Put back the handlers install_stop_signals replaced."""
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def log_line(text: str) -> None:
    """Print a progress line on stderr, prefixed like the command's errors."""
    print(f'{PROG}: {text}', file=sys.stderr, flush=True)
