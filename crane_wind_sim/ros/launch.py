"""Processes of a ROS graph on one machine, without ros2 launch: a free domain, children with logs.

Used by the test kit (crane_wind_sim.testing) and by ``crane-wind-sim demo``; no rclpy here.

Isolation: :func:`isolated_domain` takes a ROS domain id that no other user of it on this machine
holds (an exclusive lock on a file per id in the temporary directory, released when the block
ends or the process dies), from ``CRANE_SIM_DOMAIN_IDS`` (``FIRST-LAST``; default 1-101, the
ids ROS 2 calls safe on Linux), and points ``ROS_DOMAIN_ID`` at it for the block.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO

from ..errors import LaunchError, LaunchTimeout
from ..process import die_with_parent

__all__ = [
    'DEFAULT_DOMAIN_IDS',
    'DOMAIN_IDS_ENV',
    'LaunchError',
    'LaunchTimeout',
    'Launched',
    'domain_ids',
    'isolated_domain',
    'stop_all',
    'wait_for',
]

DOMAIN_IDS_ENV = 'CRANE_SIM_DOMAIN_IDS'
DEFAULT_DOMAIN_IDS = range(1, 102)


def domain_ids() -> range:
    """Return the domain ids isolated_domain() draws from (CRANE_SIM_DOMAIN_IDS, else 1-101).

    Raises:
        LaunchError: CRANE_SIM_DOMAIN_IDS is not FIRST-LAST within 0-232.
    """
    text = os.environ.get(DOMAIN_IDS_ENV)
    if not text:
        return DEFAULT_DOMAIN_IDS
    first, sep, last = text.partition('-')
    try:
        ids = range(int(first), int(last if sep else first) + 1)
    except ValueError:
        msg = f'{DOMAIN_IDS_ENV}={text!r} is not FIRST-LAST (e.g. 1-101)'
        raise LaunchError(msg) from None
    if not ids or ids.start < 0 or ids.stop > 233:
        msg = f'{DOMAIN_IDS_ENV}={text!r}: domain ids must lie in 0-232'
        raise LaunchError(msg)
    return ids


@contextlib.contextmanager
def isolated_domain() -> Iterator[int]:
    """Hold a ROS domain id no other user of this function on the machine holds; yield it.

    For the block, os.environ has ``ROS_DOMAIN_ID`` set to it and
    ``ROS_AUTOMATIC_DISCOVERY_RANGE`` set to ``LOCALHOST`` (both restored afterwards), so that
    the processes started in it join the domain and nothing leaves the machine.

    Raises:
        LaunchError: Every id of the range is held.
    """
    ids = list(domain_ids())
    first = random.Random(os.getpid() ^ time.monotonic_ns()).randrange(len(ids))
    held: IO[str] | None = None
    domain = -1
    for i in range(len(ids)):
        candidate = ids[(first + i) % len(ids)]
        handle = (Path(tempfile.gettempdir()) / f'crane_wind_sim-domain-{candidate}.lock').open('a')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        held, domain = handle, candidate
        break
    if held is None:
        msg = f'every ROS domain id of {ids[0]}-{ids[-1]} is held by another run (set {DOMAIN_IDS_ENV})'
        raise LaunchError(msg)
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    try:
        yield domain
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        held.close()  # releases the lock


def wait_for(condition: Callable[[], bool], spin: Callable[[], None], *, timeout: float, what: str) -> None:
    """Call spin until condition() holds.

    Raises:
        LaunchTimeout: Not within timeout seconds (wall time); the message names what.
    """
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            msg = f'timed out after {timeout:g} s waiting for {what}'
            raise LaunchTimeout(msg)
        spin()


def _child_setup(launcher: int, preexec: Callable[[], None] | None) -> Callable[[], None]:
    """Return what a child runs before it starts: die with its launcher, take SIGINT, then preexec.

    SIGINT is how a launcher stops its children (:meth:`Launched.stop`, :func:`stop_all`): a
    launcher started in the background of a script inherits SIGINT ignored, and would hand that
    on (an ignored signal stays ignored across exec), so the child gets it back at its default.
    """

    def setup() -> None:
        die_with_parent(signal.SIGTERM, parent=launcher)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if preexec is not None:
            preexec()

    return setup


class Launched:
    """A child process, its output in a log file: the one way the package and its tests start processes.

    stdout and stderr go to ``log_dir/<name>.log`` (with stderr_apart, stderr to ``<name>.err``);
    without a log_dir, to unnamed temporary files that vanish with the object.
    """

    def __init__(self, args: Sequence[str], *, name: str, log_dir: Path | None = None,
                 env: Mapping[str, str] | None = None, cwd: Path | None = None, stderr_apart: bool = False,
                 preexec: Callable[[], None] | None = None) -> None:
        """Start args with os.environ and env on top (preexec runs in the child before it starts).

        The child gets SIGTERM when this process dies (:func:`~crane_wind_sim.process.die_with_parent`),
        so that it never outlives its launcher, even one killed with SIGKILL.
        """
        self.name = name
        self.args = [str(a) for a in args]
        self.log: Path | None = None
        if log_dir is not None:
            self.log = Path(log_dir) / f'{name}.log'
            self.log.parent.mkdir(parents=True, exist_ok=True)
        self._log_file = self._open(self.log)
        self._err_file = self._open(self.log.with_suffix('.err') if self.log else None) if stderr_apart else None
        # PYTHONUNBUFFERED: the log shows a Python child's lines as they come.
        self.popen = subprocess.Popen(
            self.args, env={**os.environ, 'PYTHONUNBUFFERED': '1', **(env or {})}, cwd=cwd,
            stdin=subprocess.DEVNULL, stdout=self._log_file,
            stderr=self._err_file if self._err_file is not None else subprocess.STDOUT,
            text=True, preexec_fn=_child_setup(os.getpid(), preexec),  # noqa: PLW1509 - prctl, then a test's preexec
        )

    @staticmethod
    def _open(path: Path | None) -> IO[str]:
        return path.open('w+') if path is not None else tempfile.TemporaryFile('w+')  # w+: read back with pread

    @property
    def running(self) -> bool:
        """Tell whether it has not exited."""
        return self.popen.poll() is None

    @property
    def returncode(self) -> int | None:
        """Return its exit code, None while it runs."""
        return self.popen.poll()

    @property
    def pid(self) -> int:
        """Return its process id."""
        return self.popen.pid

    @staticmethod
    def _read(file: IO[str]) -> str:
        """Return what was written to file, without moving its offset (which the child writes at)."""
        file.flush()
        chunks, offset = [], 0
        while chunk := os.pread(file.fileno(), 1 << 16, offset):
            chunks.append(chunk)
            offset += len(chunk)
        return b''.join(chunks).decode(errors='replace')

    def output(self) -> str:
        """Return what it printed so far (stdout, and stderr unless apart)."""
        return self._read(self._log_file)

    def stderr(self) -> str:
        """Return what it printed to stderr so far (its whole output unless stderr_apart)."""
        return self._read(self._err_file) if self._err_file is not None else self.output()

    def check(self) -> None:
        """Raise LaunchError if it has exited."""
        if not self.running:
            msg = f'{self.name} exited with {self.popen.returncode}:\n{self.output()[-4000:]}'
            raise LaunchError(msg)

    def wait(self, *, timeout: float) -> int:
        """Wait for its exit; return the code.

        Raises:
            LaunchTimeout: Still running after timeout s (it is left running).
        """
        try:
            return self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            msg = f'{self.name} did not exit within {timeout:g} s'
            raise LaunchTimeout(msg) from None

    def stop(self, sig: int = signal.SIGINT, *, timeout: float = 20.0) -> int:
        """Send sig (unless it exited), wait (SIGKILL after timeout s); return the exit code."""
        if self.running:
            self.popen.send_signal(sig)
        try:
            code = self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            code = self.popen.wait()
        return code

    def kill(self) -> int:
        """SIGKILL it (unless it exited) and reap it; return the exit code."""
        if self.running:
            self.popen.kill()
        return self.popen.wait()


def stop_all(processes: Sequence[Launched], sig: int = signal.SIGINT, *, timeout: float = 20.0) -> list[int]:
    """Send sig to every process at once, wait for all (SIGKILL after timeout s); return their codes.

    One deadline for all: a graph of n processes stops in the time of its slowest, not of their sum.
    """
    for p in processes:
        if p.running:
            p.popen.send_signal(sig)
    deadline = time.monotonic() + timeout
    codes = []
    for p in processes:  # sig once only: a second Ctrl-C can cut a child's own clean-up short
        try:
            codes.append(p.popen.wait(timeout=max(0.0, deadline - time.monotonic())))
        except subprocess.TimeoutExpired:
            codes.append(p.kill())
    return codes
