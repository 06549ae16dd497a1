"""Harnesses for the record and play tests: commands in subprocesses, a function in a thread.

Their probe is the kit's (crane_wind_sim.testing.Probe).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rclpy.qos import QoSProfile, ReliabilityPolicy

from crane_wind_sim.ros.launch import Launched, LaunchTimeout

ROOT = Path(__file__).resolve().parents[2]
BEST_EFFORT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)


@contextmanager
def in_thread(target: Callable[[threading.Event], Any]) -> Iterator[dict[str, Any]]:
    """Run target(stop) in a thread; on exit set stop and join; the dict gets 'result' or 'error'."""
    stop = threading.Event()
    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out['result'] = target(stop)
        except BaseException as err:  # noqa: BLE001 - handed to the test
            out['error'] = err

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        yield out
    finally:
        stop.set()
        thread.join(timeout=30.0)
        assert not thread.is_alive(), 'the thread did not stop'
    if 'error' in out:
        raise out['error']


class Command(Launched):
    """``python -m crane_wind_sim ARGS`` (or another module) in a subprocess."""

    def __init__(self, args: list[str], *, module: str = 'crane_wind_sim', cwd: Path | None = None) -> None:
        """Start it with the test's environment (its ROS_DOMAIN_ID)."""
        super().__init__([sys.executable, '-m', module, *args], name=module, cwd=cwd or ROOT, stderr_apart=True)

    def stop(self, sig: int = signal.SIGINT, *, timeout: float = 20.0) -> tuple[int, str, str]:
        """Send sig (unless it ended), wait; return (exit code, stdout, stderr)."""
        if self.running:
            self.popen.send_signal(sig)
        return self.wait(timeout=timeout)

    def wait(self, *, timeout: float = 60.0) -> tuple[int, str, str]:
        """Wait for the exit; return (exit code, stdout, stderr)."""
        try:
            code = super().wait(timeout=timeout)
        except LaunchTimeout:
            self.kill()
            raise AssertionError(f'{self.args} did not end within {timeout:g} s:\n{self.stderr()}') from None
        return code, self.output(), self.stderr()


def matched(log: str, topic: str) -> int:
    """Return how many subscriptions the player's log last said a played topic is matched by (0 if none)."""
    counts = re.findall(rf' {re.escape(topic)}: matched by (\d+) subscriptions?$', log, flags=re.MULTILINE)
    return int(counts[-1]) if counts else 0


def run(args: list[str], *, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Run ``python -m crane_wind_sim ARGS`` to its end."""
    return subprocess.run(
        [sys.executable, '-m', 'crane_wind_sim', *args], cwd=ROOT, env=dict(os.environ),
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout, check=False,
    )
