"""Shared pieces of the fault tests: malformed messages, the node and the recorder in subprocesses, a full disk."""

from __future__ import annotations

import ctypes
import os
import resource
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from crane_wind_sim.messages import interface
from crane_wind_sim.ros.launch import Launched, LaunchTimeout
from crane_wind_sim.stamps import stamp
from crane_wind_sim.testing import Received

from ..ros.support import ROOT, Harness

T = interface.TYPESTORE.types
DIAGNOSTICS = 'diagnostic_msgs/msg/DiagnosticArray'
STARTUP_S = 60.0
"""Time allowed for a subprocess node's first outputs (a cold numba cache compiles first)."""


# Messages -----------------------------------------------------------------------------------


def header(frame: str = '', time_ns: int = 0) -> Any:
    """Return a header."""
    return T['std_msgs/msg/Header'](stamp=stamp(time_ns, T['builtin_interfaces/msg/Time']), frame_id=frame)


def joint_command(names: list[str], position: list[float] = (), velocity: list[float] = (), time_ns: int = 0) -> Any:
    """Return a joint_commands message of names and arrays given apart (of any lengths: malformed on purpose).

    The kit's crane_wind_sim.testing.joint_command makes well-formed ones; the wind messages are
    the kit's (wind_speed, wind_velocity).
    """
    return T['sensor_msgs/msg/JointState'](
        header=header('', time_ns), name=list(names),
        position=np.array(position, dtype=np.float64), velocity=np.array(velocity, dtype=np.float64),
        effort=np.array([], dtype=np.float64),
    )


def commands(values: list[float]) -> Any:
    """Return a ~/commands message."""
    layout = T['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    return T['std_msgs/msg/Float64MultiArray'](layout=layout, data=np.array(values, dtype=np.float64))


# The node in-process --------------------------------------------------------------------------


def reset(h: Harness) -> Any:
    """Call ~/reset; return the response."""
    from std_srvs.srv import Trigger

    return h.call(Trigger, '/crane_wind_sim/reset', Trigger.Request())


def status(h: Harness, suffix: str) -> Any:
    """Return the node's status whose name ends with suffix (without starting a new period)."""
    (s,) = [s for s in h.node.diagnostic_statuses(mark=False) if s.name.endswith(suffix)]
    return s


def latest_statuses(box: Received) -> dict[str, tuple[int, str, dict[str, str]]]:
    """Return the latest (level, message, values) of every status name received on /diagnostics."""
    out = {}
    for msg in box.messages:
        for s in msg.status:
            out[s.name] = (s.level, s.message, {kv.key: kv.value for kv in s.values})
    return out


def diagnostic_seen(box: Received, name: str, test: Callable[[int, str, dict[str, str]], bool]) -> Callable[[], bool]:
    """Return a condition: the last /diagnostics message received has a status name passing test."""

    def seen() -> bool:
        if not box:
            return False
        for s in box.latest.status:
            if s.name == name:
                return test(s.level, s.message, {kv.key: kv.value for kv in s.values})
        return False

    return seen


# Subprocesses -------------------------------------------------------------------------------


class Child(Launched):
    """A command of this package in a subprocess, with the test's environment (its ROS_DOMAIN_ID)."""

    def __init__(self, args: list[str], *, preexec: Callable[[], None] | None = None) -> None:
        """Start ``python ARGS``."""
        super().__init__([sys.executable, *args], name='child', cwd=ROOT, stderr_apart=True, preexec=preexec)

    def stop(self, sig: int = signal.SIGINT, *, timeout: float = 30.0) -> tuple[int, str]:
        """Send sig (unless it ended), wait; return (exit code, stderr)."""
        if self.running:
            self.popen.send_signal(sig)
        return self.wait(timeout=timeout)

    def wait(self, *, timeout: float = 60.0) -> tuple[int, str]:
        """Wait for the exit (killing it after timeout s); return (exit code, stderr)."""
        try:
            code = super().wait(timeout=timeout)
        except LaunchTimeout:
            self.kill()
            msg = f'{self.args} did not end within {timeout:g} s:\n{self.stderr()}'
            raise AssertionError(msg) from None
        return code, self.stderr()


def node_process(params: Mapping[str, Any] | None = None) -> Child:
    """Start the node (python -m crane_wind_sim.ros.executable) with -p parameters."""
    args = ['-m', 'crane_wind_sim.ros.executable', '--ros-args']
    for name, value in (params or {}).items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ['-p', f'{name}:={text}']
    return Child(args)


def recorder_process(bag: Path, *topics: str, flush: float = 0.2, preexec: Callable[[], None] | None = None) -> Child:
    """Start ``crane-wind-sim record -o BAG`` (default topics unless given)."""
    return Child(['-m', 'crane_wind_sim', 'record', '-o', str(bag), '--flush-interval', str(flush), *topics],
                 preexec=preexec)


def snapshot_counts(bag: Path) -> dict[str, int]:
    """Return messages per topic of a recording's last flush snapshot (empty if none yet)."""
    try:
        text = (bag / 'metadata.yaml').read_text()
        info = yaml.load(text, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))['rosbag2_bagfile_information']
        return {x['topic_metadata']['name']: int(x['message_count']) for x in info['topics_with_message_count']}
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return {}


def run_cli(args: list[str], *, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """Run ``python -m crane_wind_sim ARGS`` to its end."""
    return subprocess.run(
        [sys.executable, '-m', 'crane_wind_sim', *args], cwd=ROOT, env=dict(os.environ),
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=timeout, check=False,
    )


def one_line(stderr: str, prefix: str = 'crane-wind-sim: error: ') -> str:
    """Return the one error line of stderr (log lines of the command before it are allowed)."""
    assert 'Traceback' not in stderr, stderr
    errors = [line for line in stderr.strip().splitlines() if 'error' in line]
    assert len(errors) == 1, stderr
    assert errors[0].startswith(prefix), stderr
    return errors[0]


# A full disk --------------------------------------------------------------------------------

FULL_DISK_BYTES = 1 << 20
"""Room on the full disk: 1 MiB."""


def _mount(target: Path, size: int) -> bool:
    libc = ctypes.CDLL(None, use_errno=True)
    data = f'size={size}'.encode()
    return libc.mount(b'tmpfs', str(target).encode(), b'tmpfs', 0, data) == 0


def resize(target: Path, size: int) -> None:
    """Give a tmpfs mounted by full_disk more room (the user freeing space)."""
    libc = ctypes.CDLL(None, use_errno=True)
    ms_remount = 32
    if libc.mount(b'tmpfs', str(target).encode(), b'tmpfs', ms_remount, f'size={size}'.encode()) != 0:
        msg = f'cannot resize the tmpfs at {target}: errno {ctypes.get_errno()}'
        raise OSError(msg)


@contextmanager
def tmpfs(target: Path, size: int = FULL_DISK_BYTES) -> Iterator[Path]:
    """Mount a tmpfs of size bytes at target (root only); skip the test if it cannot be mounted."""
    target.mkdir()
    if os.geteuid() != 0 or not _mount(target, size):
        pytest.skip('cannot mount a tmpfs here (needs root)')
    try:
        yield target
    finally:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.umount2(str(target).encode(), 2)  # MNT_DETACH


def file_size_limit(size: int = FULL_DISK_BYTES) -> Callable[[], None]:
    """Return a preexec_fn that caps the child's files at size bytes (RLIMIT_FSIZE).

    Python ignores SIGXFSZ, so a write past the cap fails with EFBIG ('File too large') as a
    full disk fails with ENOSPC.
    """

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))

    return limit
