"""The sweep's loop: the runs not yet finished go to a backend; each result is journaled as it ends.

A sweep writes into its directory (see results.py). Run again on the same directory with the same
spec, it skips the runs the journal holds (failed ones too, unless retry_failed) and does the
rest: so an interrupted sweep (Ctrl-C, SIGTERM turned into KeyboardInterrupt, a kill, a lost
cluster) resumes where it stopped. The table and the plots are made from the journal and the spec
alone, sorted by run index, so they do not depend on where or in which order the runs executed.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, NamedTuple

from ..errors import SweepError
from .backends import make_backend
from .results import JOURNAL, LOCK, TABLE, Journal, read_manifest_digest, row, write_manifest, write_table
from .runs import RunDef, describe, run_def, run_seed
from .simulate import RunResult
from .spec import SweepSpec

Report = Callable[[str], None]


class SweepSummary(NamedTuple):
    """What a sweep did."""

    out: Path
    total: int
    ok: int
    """Runs finished without failure (this time and before)."""
    failed: int
    skipped: int
    """Runs found finished in the journal and not run again."""
    executed: int
    """Runs executed this time."""
    elapsed: float
    """Wall time of this call, s."""
    table: Path
    plots: tuple[Path, ...]
    rows: list[dict[str, Any]]
    """The table's rows, as values."""


class _Progress:
    def __init__(self, total: int, done: int, report: Report, interval: float) -> None:
        self.total = total
        self.done = done
        self.start_done = done
        self.failed = 0
        self.report = report
        self.interval = interval
        self.start = time.monotonic()
        self.last = self.start
        self.shown = -1

    def count(self, result: RunResult) -> None:
        self.done += 1
        self.failed += result.status != 'ok'

    def rate(self) -> float:
        return (self.done - self.start_done) / max(time.monotonic() - self.start, 1e-9)

    def tick(self, *, force: bool = False) -> None:
        now = time.monotonic()
        if self.done == self.shown or (not force and now - self.last < self.interval):
            return
        self.last = now
        self.shown = self.done
        rate = self.rate()
        left = self.total - self.done
        eta = f', about {left / rate:.0f} s left' if rate > 0.0 and left else ''
        failed = f' ({self.failed} failed)' if self.failed else ''
        self.report(f'{self.done}/{self.total} runs{failed}, {rate:.2f} runs/s{eta}')


_HELD: set[IO[str]] = set()
"""The lock files this process holds: a forked child closes its copies, so it never holds a lock."""


def _release_in_child() -> None:
    for f in list(_HELD):
        f.close()  # the child's copy only: the parent's descriptor keeps the flock
    _HELD.clear()


os.register_at_fork(after_in_child=_release_in_child)


def _lock(out: Path) -> IO[str]:
    """Return the open lock file of a sweep directory, held until it is closed (_unlock).

    A flock belongs to the open file, which a forked worker shares: each forked child closes its
    copy at once, so only this process holds the lock and a killed sweep leaves it free.

    Raises:
        SweepError: Another sweep holds it.
    """
    f = (out / LOCK).open('a', encoding='utf-8')
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        return f
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.close()
        msg = f'{out}: another sweep is running in this directory'
        raise SweepError(msg) from None
    _HELD.add(f)
    return f


def _unlock(f: IO[str]) -> None:
    _HELD.discard(f)
    f.close()


def _start(spec: SweepSpec, out: Path, *, fresh: bool) -> Journal:
    journal = Journal(out / JOURNAL)
    if fresh:
        for name in (JOURNAL, TABLE):
            (out / name).unlink(missing_ok=True)
    else:
        digest = read_manifest_digest(out)
        if digest is not None and digest != spec.digest:
            msg = (f'{out} holds a sweep of another spec (or of changed parameter files): give another '
                   'output directory, or --fresh to discard its results')
            raise SweepError(msg)
        if digest is None and journal.path.exists():
            msg = f'{out} has a journal {JOURNAL} but no manifest: not a sweep directory (--fresh discards it)'
            raise SweepError(msg)
    write_manifest(out, spec)
    return journal


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    in_process: bool | None = None,
    fresh: bool = False,
    retry_failed: bool = False,
    plots: bool = True,
    report: Report | None = None,
    progress_interval: float = 1.0,
    on_result: Callable[[RunResult], None] | None = None,
) -> SweepSummary:
    """Run (or resume) a sweep into the directory out; write its table and plots.

    Args:
        spec: The sweep.
        out: Its directory.
        workers: Local worker processes (default: every core); 1 runs in this process.
        scheduler: Address of a Dask scheduler: run there instead.
        in_process: Run in this process (default: when workers is 1).
        fresh: Discard the results already in out.
        retry_failed: Run again the runs the journal holds as failed.
        plots: Draw the summary plots when every run has finished.
        report: Called with each progress line and each failed run (default: nothing).
        progress_interval: Seconds between progress lines.
        on_result: Called with each result after it is journaled.

    Raises:
        SweepError: out holds another sweep, or the machinery failed (finished runs are kept).
        KeyboardInterrupt: Interrupted; the finished runs are journaled and tabled.
    """
    began = time.monotonic()
    say: Report = report or (lambda _text: None)
    progress_interval = max(progress_interval, 0.01)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lock = _lock(out)
    try:
        return _run(spec, out, began, say, _Options(workers, scheduler, in_process, fresh, retry_failed, plots,
                                                    progress_interval, on_result))
    finally:
        _unlock(lock)


class _Options(NamedTuple):
    workers: int | None
    scheduler: str | None
    in_process: bool | None
    fresh: bool
    retry_failed: bool
    plots: bool
    progress_interval: float
    on_result: Callable[[RunResult], None] | None


def _run(spec: SweepSpec, out: Path, began: float, say: Report, opt: _Options) -> SweepSummary:
    journal = _start(spec, out, fresh=opt.fresh)
    results = journal.read()
    for i, r in results.items():
        if i >= spec.total or r.seed != run_seed(spec.seed, i):
            msg = f'{journal.path}: run {i} does not belong to this spec (--fresh discards the results)'
            raise SweepError(msg)
    if opt.retry_failed:
        results = {i: r for i, r in results.items() if r.status == 'ok'}
    skipped = len(results)
    todo = [i for i in range(spec.total) if i not in results]
    if skipped:
        failed = sum(r.status != 'ok' for r in results.values())
        say(f'resuming: {skipped} of {spec.total} runs already done'
            + (f' ({failed} failed; --retry-failed runs them again)' if failed else ''))
    progress = _Progress(spec.total, skipped, say, opt.progress_interval)
    executed = 0

    def record(run: RunDef, result: RunResult) -> None:
        nonlocal executed
        journal.append(result)
        results[run.number] = result
        executed += 1
        progress.count(result)
        if result.status != 'ok':
            say(f'run {run.number} failed ({describe(run)}): {result.error}')
        if opt.on_result is not None:
            opt.on_result(result)

    try:
        if todo:
            _execute(spec, todo, record, progress, say,
                     workers=opt.workers, scheduler=opt.scheduler, in_process=opt.in_process)
    except KeyboardInterrupt:
        _finish(spec, out, results, plots=False)
        say(f'interrupted: {len(results)} of {spec.total} runs done; run the same command again to resume')
        raise
    except SweepError:
        _finish(spec, out, results, plots=False)
        raise
    finally:
        journal.close()
    table, figures, rows = _finish(spec, out, results, plots=opt.plots)
    ok = sum(r.status == 'ok' for r in results.values())
    return SweepSummary(out, spec.total, ok, len(results) - ok, skipped, executed,
                        time.monotonic() - began, table, figures, rows)


def _execute(
    spec: SweepSpec, todo: list[int], record: Callable[[RunDef, RunResult], None], progress: _Progress,
    say: Report, *, workers: int | None, scheduler: str | None, in_process: bool | None,
) -> None:
    backend = make_backend(spec, workers=workers, scheduler=scheduler, in_process=in_process, report=say)
    say(f'{spec.name}: {len(todo)} of {spec.total} runs on {backend.description}')
    serial = backend.workers == 1 and in_process is not False and scheduler is None
    pending: dict[Any, RunDef] = {}
    queue = iter(todo)
    progress.start = progress.last = time.monotonic()
    cancel = True
    try:
        while True:
            while len(pending) < (1 if serial else 2 * backend.workers):  # a queue to keep each busy
                index = next(queue, None)
                if index is None:
                    break
                run = run_def(spec, index)
                pending[backend.submit(run)] = run
            if not pending:
                break
            for future in sorted(backend.wait(pending, progress.interval), key=lambda f: pending[f].number):
                run = pending.pop(future)
                record(run, backend.outcome(future, run))
            progress.tick()
        cancel = False
    finally:
        backend.close(cancel=cancel)
        if cancel:  # keep what finished while the backend stopped
            for future, run in sorted(pending.items(), key=lambda x: x[1].number):
                done = getattr(future, 'done', lambda: False)()
                if done and not getattr(future, 'cancelled', lambda: False)():
                    try:
                        record(run, backend.outcome(future, run))
                    except Exception:  # noqa: BLE001 - stopping anyway: keep what can be kept
                        continue
    progress.tick(force=True)


def _finish(
    spec: SweepSpec, out: Path, results: dict[int, RunResult], *, plots: bool
) -> tuple[Path, tuple[Path, ...], list[dict[str, Any]]]:
    rows = [row(run_def(spec, i), results[i]) for i in sorted(results)]
    table = out / TABLE
    write_table(table, spec, rows)
    figures: tuple[Path, ...] = ()
    if plots and len(results) == spec.total and any(r['status'] == 'ok' for r in rows):
        from .plots import plot_sweep

        figures = tuple(plot_sweep(spec, rows, out / 'plots'))
    return table, figures, rows
