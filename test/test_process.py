"""crane_wind_sim.process: nothing the package starts outlives its parent, however the parent ends."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from crane_wind_sim import process
from crane_wind_sim.bag import read_custom_data
from crane_wind_sim.bag.keys import STATE_KEY
from crane_wind_sim.ros.launch import Launched, stop_all

from .processes import alive, wait_until

ROOT = Path(__file__).resolve().parents[1]
GONE_S = 5.0
"""How soon a child must be gone after its parent was killed, s."""


def read_line(stream: object, *, timeout: float, what: str) -> str:
    """Read one line of a pipe within timeout s (the parent prints its child's pid, then waits)."""
    import selectors

    with selectors.DefaultSelector() as sel:
        sel.register(stream, selectors.EVENT_READ)  # type: ignore[arg-type]
        if not sel.select(timeout):
            pytest.fail(f'not within {timeout:g} s: {what}')
    return stream.readline()  # type: ignore[attr-defined, no-any-return]


@pytest.fixture
def parent() -> Iterator[Callable[[str], tuple[subprocess.Popen[str], int]]]:
    """Start a Python parent running a script that prints its child's pid; yield (parent, child pid)."""
    started: list[tuple[subprocess.Popen[str], int]] = []

    def start(script: str) -> tuple[subprocess.Popen[str], int]:
        proc = subprocess.Popen([sys.executable, '-c', script], cwd=ROOT, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        child = int(read_line(proc.stdout, timeout=60.0, what="the parent to print its child's pid"))
        started.append((proc, child))
        return proc, child

    yield start
    for proc, child in started:
        proc.kill()
        proc.communicate()
        if alive(child):
            os.kill(child, signal.SIGKILL)


def test_a_launched_child_dies_with_its_killed_launcher(parent: Callable[[str], tuple[subprocess.Popen[str], int]]) -> None:
    """SIGKILL of a process that started a Launched child: the kernel stops the child (SIGTERM)."""
    proc, child = parent(
        'import sys, time\n'
        'from crane_wind_sim.ros.launch import Launched\n'
        "child = Launched([sys.executable, '-c', 'import time; time.sleep(600)'], name='sleeper')\n"
        'print(child.pid, flush=True)\n'
        'time.sleep(600)\n'
    )
    assert alive(child)
    proc.kill()
    proc.wait()
    wait_until(lambda: not alive(child), timeout=GONE_S, what=f'the orphaned child {child} to die')


def test_a_command_dies_with_its_parent_and_closes_its_bag(
    parent: Callable[[str], tuple[subprocess.Popen[str], int]], ros_domain_id: int, tmp_path: Path
) -> None:
    """crane-wind-sim record started by a plain Popen: its parent's death stops it as SIGTERM does."""
    bag = tmp_path / 'rec'
    proc, child = parent(
        'import signal, subprocess, sys, time\n'
        'signal.signal(signal.SIGHUP, signal.SIG_DFL)\n'  # not under nohup, whatever ran the suite
        f"rec = subprocess.Popen([sys.executable, '-m', 'crane_wind_sim', 'record', '-o', {str(bag)!r},"
        " '--flush-interval', '0.2', '/wind/speed'], stdin=subprocess.DEVNULL)\n"
        'print(rec.pid, flush=True)\n'
        'time.sleep(600)\n'
    )
    wait_until(lambda: (bag / 'metadata.yaml').is_file(), timeout=60.0, what='the recorder to open its bag')
    proc.kill()
    proc.wait()
    wait_until(lambda: not alive(child), timeout=GONE_S + 10.0, what=f'the orphaned recorder {child} to stop')
    assert STATE_KEY not in read_custom_data(bag)  # closed complete, not left as after a crash
    _, err = proc.communicate()  # the recorder's stderr too: it inherited its parent's
    assert 'Traceback' not in err, err[-2000:]


def test_under_nohup_sighup_is_no_stop_signal() -> None:
    """SIGHUP ignored (nohup): the process is meant to outlive its shell; else SIGHUP stops it."""
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        assert process.detached()
        assert process.stop_signals() == (signal.SIGINT, signal.SIGTERM)
    finally:
        signal.signal(signal.SIGHUP, previous)
    if previous is not signal.SIG_IGN:
        assert not process.detached()
        assert process.stop_signals() == (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def test_stops_as_interrupt_turns_sigterm_and_sighup_into_keyboard_interrupt() -> None:
    """Inside the block SIGTERM and SIGHUP raise KeyboardInterrupt; after it the old handlers are back."""
    inherited = signal.signal(signal.SIGHUP, signal.SIG_DFL)  # not under nohup, whatever ran the suite
    try:
        before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
        for sig in (signal.SIGTERM, signal.SIGHUP):
            with pytest.raises(KeyboardInterrupt), process.stops_as_interrupt():
                signal.raise_signal(sig)
        assert {s: signal.getsignal(s) for s in before} == before
    finally:
        signal.signal(signal.SIGHUP, inherited)


def test_stop_all_stops_a_graph_in_the_time_of_its_slowest() -> None:
    """stop_all signals every process before it waits: n stubborn processes cost one timeout, not n."""
    stubborn = ('import signal, sys, time; signal.signal(signal.SIGINT, signal.SIG_IGN);'
                ' print("ready", flush=True); time.sleep(600)')
    procs = [Launched([sys.executable, '-c', stubborn], name=f'stubborn{i}') for i in range(3)]
    try:
        for p in procs:
            wait_until(lambda p=p: 'ready' in p.output(), timeout=60.0, what=f'{p.name} to start')
        start = time.monotonic()
        codes = stop_all(procs, timeout=2.0)
        took = time.monotonic() - start
    finally:
        for p in procs:
            p.kill()
    assert codes == [-signal.SIGKILL] * 3
    assert took < 4.0, f'{took:.2f} s for three processes with a 2 s timeout (one after the other: 6 s)'


def test_a_launched_child_takes_sigint_though_its_launcher_ignores_it(tmp_path: Path) -> None:
    """A launcher in the background of a script ignores SIGINT; its Launched children still stop on it."""
    script = (
        'import signal, sys\n'
        'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'  # as a background job of a script starts
        'from crane_wind_sim.ros.launch import Launched\n'
        "child = Launched([sys.executable, '-c', 'import time; print(\"ready\", flush=True); time.sleep(600)'],"
        " name='sleeper')\n"
        'import time\n'
        "deadline = time.monotonic() + 60\n"
        "while 'ready' not in child.output() and time.monotonic() < deadline:\n"
        '    time.sleep(0.02)\n'
        'print(child.stop(timeout=10.0))\n'
    )
    result = subprocess.run([sys.executable, '-c', script], cwd=ROOT, capture_output=True, text=True,
                            stdin=subprocess.DEVNULL, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == [str(-signal.SIGINT)], result.stdout  # stopped by it, not SIGKILLed after 10 s


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_stop_within_the_block_is_told_after_its_interrupt(sig: signal.Signals) -> None:
    """A stop signal in stops_as_interrupt(): a KeyboardInterrupt, and stop_requested() says one came."""
    with pytest.raises(KeyboardInterrupt), process.stops_as_interrupt():
        assert not process.stop_requested()
        os.kill(os.getpid(), sig)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:  # the handler runs between two bytecodes, at once
            pass
    assert process.stop_requested()
