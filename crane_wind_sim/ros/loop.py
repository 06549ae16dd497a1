"""The real-time loop: a thread of its own that runs the node's ticks when they are due.

An rclpy executor costs the better part of a millisecond of CPU per wake-up, in Python, whatever
the callback does (an empty node with a 100 Hz timer takes about 9 % of a core), and its timers
fire late whenever other callbacks are queued before them. A simulator in a control stack must
keep its period, so the ticks do not run on an executor timer: this thread sleeps until the
next tick is due on the steady clock (absolute deadlines kept by schedule.py, so lateness does
not accumulate), runs it and sleeps again. The executor's thread wakes only for what comes in:
messages, services, parameter changes and the diagnostics timer.

The loop knows nothing of the node. It calls run_due(now_ns), which runs what is due at steady
time now_ns and returns when to call again: a steady time in ns, or None for at once. wake()
cuts the current wait short (a pause, a resumption, a new period, a stop).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from .. import stamps

ERROR_PAUSE_S = 0.1
"""Wait after run_due raised, before calling it again, s."""


class Loop:
    """A thread that calls run_due at the times it asks for, until stopped."""

    def __init__(
        self,
        run_due: Callable[[int], int | None],
        *,
        name: str,
        on_error: Callable[[Exception], bool],
    ) -> None:
        """Prepare the thread (start() starts it).

        Args:
            run_due: Runs what is due at steady time now_ns (time.monotonic_ns()); returns the
                steady time to call it again, ns, or None to call it again at once.
            name: The thread's name.
            on_error: Called with what run_due raised; returns False to end the loop.
        """
        self._run_due = run_due
        self._on_error = on_error
        self._bell = threading.Lock()
        """Locked while no wake-up is pending: the loop waits by acquiring it, wake() releases it."""
        self._bell.acquire()
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        """Start the thread."""
        self._thread.start()

    def wake(self) -> None:
        """Call run_due now rather than at the time it asked for."""
        try:
            self._bell.release()
        except RuntimeError:
            pass  # a wake-up is pending already

    def stop(self, timeout: float = 5.0) -> bool:
        """Stop the thread after the call in progress; return whether it ended within timeout s."""
        self._stopping = True
        self.wake()
        if self._thread.ident is None:
            return True
        if self._thread is not threading.current_thread():
            self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def running(self) -> bool:
        """Return whether the thread is running."""
        return self._thread.is_alive()

    def _run(self) -> None:
        while not self._stopping:  # a stop() after this look wakes the wait below at once
            try:
                when = self._run_due(time.monotonic_ns())
            except Exception as exc:  # noqa: BLE001 - a fault in a tick must not end the node's loop silently
                if not self._on_error(exc):
                    return
                when = time.monotonic_ns() + stamps.from_seconds(ERROR_PAUSE_S)
            if when is None or self._stopping:
                continue
            wait = (when - time.monotonic_ns()) * 1e-9
            if wait > 0.0:
                self._bell.acquire(timeout=wait)  # True: woken, the wake-up taken
