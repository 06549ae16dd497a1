"""ros.launch: the one subprocess wrapper (Launched) and wait_for, which time out with LaunchTimeout."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from crane_wind_sim.errors import CraneSimError
from crane_wind_sim.ros.launch import Launched, LaunchError, LaunchTimeout, wait_for

SPEAKER = [sys.executable, '-c', 'import sys; print("out"); print("err", file=sys.stderr)']


def test_output_in_a_temporary_file_stderr_apart() -> None:
    """Without a log directory the output goes to temporary files; stderr_apart keeps the streams apart."""
    proc = Launched(SPEAKER, name='speaker', stderr_apart=True)
    assert proc.wait(timeout=60.0) == 0
    assert proc.log is None
    assert (proc.output(), proc.stderr()) == ('out\n', 'err\n')


def test_output_in_the_log_directory(tmp_path: Path) -> None:
    """With a log directory both streams go to <name>.log, readable while and after it runs."""
    proc = Launched(SPEAKER, name='speaker', log_dir=tmp_path)
    assert proc.wait(timeout=60.0) == 0
    assert proc.log == tmp_path / 'speaker.log'
    assert sorted(proc.output().split()) == ['err', 'out']
    assert sorted(proc.log.read_text().split()) == ['err', 'out']
    with pytest.raises(LaunchError, match='speaker exited with 0:\n'):
        proc.check()


def test_timeouts_are_launch_timeouts() -> None:
    """Launched.wait and wait_for raise LaunchTimeout (a LaunchError, under the root), not AssertionError."""
    proc = Launched([sys.executable, '-c', 'import time; time.sleep(60)'], name='sleeper')
    try:
        with pytest.raises(LaunchTimeout, match='sleeper did not exit within 0.2 s'):
            proc.wait(timeout=0.2)
        assert proc.running
    finally:
        assert proc.kill() != 0
    with pytest.raises(LaunchTimeout, match='timed out after 0.05 s waiting for nothing'):
        wait_for(lambda: False, lambda: None, timeout=0.05, what='nothing')
    assert issubclass(LaunchTimeout, LaunchError)
    assert issubclass(LaunchTimeout, CraneSimError)
    assert not issubclass(LaunchTimeout, AssertionError)
