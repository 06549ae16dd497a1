"""Tests of running sweeps: the same table wherever they ran, failed runs, resuming after an interruption."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crane_wind_sim.app.cli import main
from crane_wind_sim.sweep import RunResult, SweepError, run_sweep
from crane_wind_sim.sweep.results import JOURNAL, LOCK, TABLE

from .support import small, spec_of, write_spec


def _table(out: Path) -> bytes:
    return (out / TABLE).read_bytes()


@pytest.fixture(scope='module')
def reference(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """Return the table of the small sweep run in this process, uninterrupted."""
    out = tmp_path_factory.mktemp('reference')
    summary = run_sweep(spec_of(small()), out, workers=1, plots=False)
    assert summary.ok == 4 and summary.failed == 0 and summary.executed == 4
    return _table(out)


def test_same_table_on_a_local_pool(tmp_path: Path, reference: bytes) -> None:
    """Two local worker processes give the table of one run in this process, byte for byte."""
    summary = run_sweep(spec_of(small()), tmp_path, workers=2, in_process=False, plots=False)
    assert summary.executed == 4
    assert _table(tmp_path) == reference


def test_failed_runs_are_reported_and_the_others_go_on(tmp_path: Path) -> None:
    """Runs the core refuses are reported with their parameters, tabled as failed, and the rest run."""
    doc = small(runs=6)
    doc['parameters']['rope.length'] = {'uniform': [30.0, 45.0]}
    spec = spec_of(doc)
    lines: list[str] = []
    summary = run_sweep(spec, tmp_path, workers=1, plots=False, report=lines.append)
    bad = [r for r in summary.rows if r['rope.length'] > 40.0]
    assert 0 < len(bad) < spec.total
    assert summary.failed == len(bad) and summary.ok == spec.total - len(bad)
    for r in summary.rows:
        assert r['status'] == ('failed' if r['rope.length'] > 40.0 else 'ok')
    failures = [x for x in lines if ' failed (' in x]
    assert len(failures) == len(bad)
    first = bad[0]
    assert any(x.startswith(f'run {first["run"]} failed (') and f'rope.length={first["rope.length"]:.6g}' in x
               and f'seed={first["seed"]}' in x and 'outside the winch limits' in x for x in failures)


def test_resume_after_an_interruption(tmp_path: Path, reference: bytes) -> None:
    """Interrupted after two runs, the sweep keeps them; run again, it does only the other two."""
    spec = spec_of(small())
    seen: list[RunResult] = []

    def interrupt(result: RunResult) -> None:
        seen.append(result)
        if len(seen) == 2:
            raise KeyboardInterrupt

    lines: list[str] = []
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path, workers=1, plots=False, on_result=interrupt, report=lines.append)
    assert len((tmp_path / JOURNAL).read_text().splitlines()) == 2
    assert any(x.startswith('interrupted: 2 of 4 runs done') for x in lines)
    lines.clear()
    summary = run_sweep(spec, tmp_path, workers=1, plots=False, report=lines.append)
    assert (summary.skipped, summary.executed) == (2, 2)
    assert lines[0] == 'resuming: 2 of 4 runs already done'
    assert _table(tmp_path) == reference
    again = run_sweep(spec, tmp_path, workers=1, plots=False)
    assert (again.skipped, again.executed) == (4, 0)


def test_another_spec_in_the_same_directory_is_refused(tmp_path: Path) -> None:
    """A directory holding another sweep's results is not mixed with a new one, unless fresh."""
    run_sweep(spec_of(small(runs=1)), tmp_path, workers=1, plots=False)
    with pytest.raises(SweepError, match=r'holds a sweep of another spec'):
        run_sweep(spec_of(small(runs=1, seed=12)), tmp_path, workers=1, plots=False)
    summary = run_sweep(spec_of(small(runs=1, seed=12)), tmp_path, workers=1, plots=False, fresh=True)
    assert (summary.skipped, summary.executed) == (0, 2)


def test_a_directory_in_use_is_refused(tmp_path: Path) -> None:
    """While a sweep holds its directory's lock, a second sweep there is refused."""
    fcntl = pytest.importorskip('fcntl')
    with (tmp_path / LOCK).open('a') as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(SweepError, match=r'another sweep is running in this directory'):
            run_sweep(spec_of(small(runs=1)), tmp_path, workers=1, plots=False)
    assert run_sweep(spec_of(small(runs=1)), tmp_path, workers=1, plots=False).executed == 2


@pytest.mark.slow
def test_ctrl_c_on_the_command_line_then_resume(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """SIGINT to `crane-wind-sim sweep` on two workers: exit 130, finished runs kept; the same command resumes."""
    # 24 runs of 100 s of sim time: seconds of work left when the first ends, more than a busy
    # machine takes to deliver the signal (12 runs of 20 s could all end before it came).
    doc = small(runs=12, duration=100.0)
    spec_path = write_spec(tmp_path / 'spec.yaml', doc)
    out = tmp_path / 'out'
    args = ['sweep', str(spec_path), '--out', str(out), '--workers', '2', '--no-plots']
    journal = out / JOURNAL
    proc = subprocess.Popen([sys.executable, '-m', 'crane_wind_sim', *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60.0
        while not (journal.exists() and journal.read_text().strip()):  # the first run has finished
            assert proc.poll() is None and time.monotonic() < deadline, 'the sweep ended or hung before its first run'
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert 'run the same command again to resume' in err
    done = len(journal.read_text().splitlines())
    assert 1 <= done < 24
    assert main(args) == 0
    assert f'resuming: {done} of 24 runs already done' in capsys.readouterr().err
    reference = run_sweep(spec_of(doc, tmp_path), tmp_path / 'reference', workers=1, plots=False)
    assert reference.executed == 24
    assert _table(out) == _table(tmp_path / 'reference')


def _children(pid: int) -> set[int]:
    """Return the pids of a process's children (Linux /proc)."""
    out: set[int] = set()
    for task in Path(f'/proc/{pid}/task').iterdir():
        out |= {int(x) for x in (task / 'children').read_text().split()}
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != 'Z'


@pytest.mark.skipif(not Path('/proc/self/task').exists(), reason='needs Linux /proc')
def test_sigkill_then_resume(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """SIGKILL to `crane-wind-sim sweep`: its workers die with it, the lock is free, the same command resumes."""
    # 24 runs of 100 s of sim time: seconds of work left when the first ends (as above).
    doc = small(runs=12, duration=100.0)
    spec_path = write_spec(tmp_path / 'spec.yaml', doc)
    out = tmp_path / 'out'
    args = ['sweep', str(spec_path), '--out', str(out), '--workers', '2', '--no-plots']
    journal = out / JOURNAL
    proc = subprocess.Popen([sys.executable, '-m', 'crane_wind_sim', *args], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: set[int] = set()
    try:
        deadline = time.monotonic() + 60.0
        while not (journal.exists() and journal.read_text().strip()):  # the first run has finished
            assert proc.poll() is None and time.monotonic() < deadline, 'the sweep ended or hung before its first run'
            time.sleep(0.01)
        workers = _children(proc.pid)
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert len(workers) >= 2  # the pool's workers (and multiprocessing's resource tracker, if any)
    deadline = time.monotonic() + 30.0
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert [w for w in workers if _alive(w)] == []
    done = len(journal.read_text().splitlines())
    assert 1 <= done < 24
    assert main(args) == 0  # not "another sweep is running in this directory"
    assert f'resuming: {done} of 24 runs already done' in capsys.readouterr().err
    assert len(journal.read_text().splitlines()) == 24


# Dask last: a LocalCluster leaves threads in this process, after which local pools use forkserver.


def test_same_table_on_a_dask_cluster(tmp_path: Path, reference: bytes) -> None:
    """A dask.distributed LocalCluster (separate worker processes) gives the same table."""
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=':0') as cluster:
        lines: list[str] = []
        summary = run_sweep(spec_of(small()), tmp_path, scheduler=cluster.scheduler_address,
                            plots=False, report=lines.append)
    assert summary.executed == 4 and summary.failed == 0
    assert any('Dask cluster' in x for x in lines)
    assert _table(tmp_path) == reference


def test_unreachable_scheduler_is_a_sweep_error(tmp_path: Path) -> None:
    """A scheduler address nobody listens on is refused with the address."""
    pytest.importorskip('distributed')
    dask = pytest.importorskip('dask')
    with dask.config.set({'distributed.comm.timeouts.connect': '1s'}), \
            pytest.raises(SweepError, match=r'cannot reach the Dask scheduler at tcp://127\.0\.0\.1:9'):
        run_sweep(spec_of(small(runs=1)), tmp_path, scheduler='tcp://127.0.0.1:9', plots=False)
