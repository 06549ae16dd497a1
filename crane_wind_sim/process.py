"""Processes that do not outlive their parent: the death signal, and the stop signals of a command.

Two rules hold for every process the package starts or is:

- A child (a :class:`~crane_wind_sim.ros.launch.Launched` process, a sweep worker) has the kernel
  signal it when its parent dies, however the parent died (SIGKILL included): :func:`die_with_parent`
  in the child, before it runs anything (Linux's ``PR_SET_PDEATHSIG``).
- An executable of the package (``crane-wind-sim``, ``crane_sim`` and the other ROS executables)
  stops on SIGINT, SIGTERM and SIGHUP alike, stopping its children and closing its files, and takes
  its parent's death as a SIGTERM (:func:`follow_parent`). Started under ``nohup`` (SIGHUP ignored),
  it is meant to outlive the shell: it then ignores SIGHUP and its parent's death, as nohup asks.

The death signal is bound to the thread that started the process: a child started from a thread
that ends is signalled then. The package starts its children from the main thread.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ['STOP_SIGNALS', 'detached', 'die_with_parent', 'follow_parent', 'stop_signals', 'stops_as_interrupt']

PR_SET_PDEATHSIG = 1
"""prctl(2) option: the signal the calling process gets when its parent dies (Linux)."""

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
"""The signals that stop an executable of the package, as Ctrl-C does."""

try:  # loaded here, not in a forked child before exec, where loading a library is not safe
    _prctl: Any = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):  # pragma: no cover - not Linux
    _prctl = None


def die_with_parent(sig: int = signal.SIGTERM, *, parent: int | None = None) -> None:
    """Have the kernel send sig to this process when its parent dies (Linux; elsewhere nothing).

    Args:
        sig: The signal; SIGTERM lets the package's executables stop their own children and close
            their files first, SIGKILL is for workers that hold nothing.
        parent: The pid this process was started by. If it is no longer the parent (it died
            before the call), sig is raised at once.
    """
    if _prctl is None:  # pragma: no cover - not Linux
        return
    _prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    if parent is not None and os.getppid() != parent:
        os.kill(os.getpid(), sig)


def detached() -> bool:
    """Tell whether this process was started to outlive its shell (under nohup: SIGHUP ignored)."""
    return signal.getsignal(signal.SIGHUP) is signal.SIG_IGN


def follow_parent() -> None:
    """At an executable's start: take the parent's death as a SIGTERM, unless started under nohup."""
    if not detached():
        die_with_parent(signal.SIGTERM, parent=os.getppid())


def stop_signals() -> tuple[int, ...]:
    """Return the signals that stop this process: SIGINT, SIGTERM, and SIGHUP unless under nohup."""
    return tuple(s for s in STOP_SIGNALS if not (s == signal.SIGHUP and detached()))


_STOP = threading.Event()
"""Set when a stop signal came within stops_as_interrupt()."""


def _interrupt(signum: int, frame: Any) -> None:
    _STOP.set()
    raise KeyboardInterrupt


def stop_requested() -> bool:
    """Tell whether a stop signal came within stops_as_interrupt().

    Its KeyboardInterrupt may have come out as another error of a C++ call it interrupted (rclpy's
    take of a message raises RuntimeError then).
    """
    return _STOP.is_set()


@contextlib.contextmanager
def stops_as_interrupt() -> Iterator[None]:
    """For the block, SIGINT, SIGTERM and SIGHUP raise KeyboardInterrupt in the main thread (stop_requested() tells).

    So the ``finally`` blocks that stop children and close files run whichever signal came. Only
    in the main thread (elsewhere the block changes nothing); the old handlers come back after.
    """
    _STOP.clear()
    try:
        # SIGINT only where Python's own handler has it (an ignored one, as a background job has, stays so).
        stops = [s for s in stop_signals() if s != signal.SIGINT or signal.getsignal(s) is signal.default_int_handler]
        previous = {s: signal.signal(s, _interrupt) for s in stops}
    except ValueError:  # not the main thread
        previous = {}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
