"""Where the runs of a sweep execute: this process, a pool of local processes, or a Dask cluster.

All three take runs one at a time (`submit`), say which have finished (`wait`) and give a run's
result (`outcome`). A run that fails inside the simulation is a result (simulate.execute_run catches
it); what `outcome` raises as SweepError is a failure of the machinery (a dead worker pool, a lost
cluster), after which the sweep stops and can be resumed.

- SerialBackend: in this process, one run per submit (`--workers 1`).
- ProcessBackend: concurrent.futures.ProcessPoolExecutor on the local cores. Workers are forked
  from this process after it has loaded the core's compiled code, so each starts warm (forkserver,
  each worker warming itself, when this process has other threads and forking would be unsafe).
  They die with their parent (even one killed with SIGKILL) and do not hold its directory lock.
- DaskBackend: a dask.distributed cluster at an address (`--scheduler`); the spec is scattered
  to the workers once and each run is a task keyed by the spec's digest and the run's index.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any, Protocol

from ..errors import SweepError
from ..package import __version__
from ..process import die_with_parent
from .runs import RunDef
from .simulate import RunResult, execute_run, warm_up
from .spec import SweepSpec


class Backend(Protocol):
    """What the sweep's loop needs of an executor."""

    description: str

    @property
    def workers(self) -> int:
        """Return how many runs execute at once."""
        ...

    def submit(self, run: RunDef) -> Any:
        """Start a run; return its future."""
        ...

    def wait(self, futures: Iterable[Any], timeout: float) -> set[Any]:
        """Return the futures that have finished, waiting up to timeout s for at least one."""
        ...

    def outcome(self, future: Any, run: RunDef) -> RunResult:
        """Return a finished run's result.

        Raises:
            SweepError: The machinery failed (not the run).
        """
        ...

    def close(self, *, cancel: bool) -> None:
        """Stop, cancelling what has not started if cancel."""
        ...


def local_cores() -> int:
    """Return the number of cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


class _Done:
    """The future of a run already executed."""

    def __init__(self, result: RunResult) -> None:
        self.result = result


class SerialBackend:
    """Runs in this process, each when it is submitted."""

    workers = 1
    description = 'this process'

    def __init__(self, spec: SweepSpec) -> None:
        """Run the runs of spec here."""
        self._spec = spec

    def submit(self, run: RunDef) -> _Done:
        """Execute the run now."""
        return _Done(execute_run(self._spec, run))

    def wait(self, futures: Iterable[Any], timeout: float) -> set[Any]:
        """Return all (they are done)."""
        return set(futures)

    def outcome(self, future: _Done, run: RunDef) -> RunResult:
        """Return its result."""
        return future.result

    def close(self, *, cancel: bool) -> None:
        """Nothing to stop."""


def _fork_safe() -> bool:
    """Tell whether this process may fork its workers: no other Python thread and no DDS thread.

    A fork copies only the calling thread; a lock held by another one stays held in the child,
    whose heap may then be in the middle of a change. The native threads of a DDS participant
    (Fast DDS names them dds.*; they outlive rclpy's shutdown, and threading does not count them)
    are such threads: a process that ran a ROS node (a test run beside ROS tests) starts its
    workers afresh instead. BLAS's worker threads are made for forking.
    """
    if threading.active_count() != 1:
        return False
    tasks = Path('/proc/self/task')
    if not tasks.is_dir():
        return True
    for task in tasks.iterdir():
        try:
            name = (task / 'comm').read_text().strip()
        except OSError:  # the thread ended meanwhile
            continue
        if name.startswith('dds.'):
            return False
    return True


def _worker_init(warm: bool, parent: int | None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and stops the pool
    die_with_parent(signal.SIGKILL, parent=parent)  # a worker holds nothing to close
    if warm:
        warm_up()


class ProcessBackend:
    """Runs in a pool of local processes."""

    def __init__(self, spec: SweepSpec, workers: int) -> None:
        """Start a pool of workers processes for the runs of spec."""
        self._spec = spec
        self.workers = workers
        fork = 'fork' in multiprocessing.get_all_start_methods() and _fork_safe()
        if fork:
            warm_up()
        method = 'fork' if fork else ('forkserver' if 'forkserver' in multiprocessing.get_all_start_methods()
                                      else 'spawn')
        self.description = f'{workers} local worker process{"es" if workers != 1 else ""} ({method})'
        self._pool = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context(method),
            initializer=_worker_init, initargs=(not fork, os.getpid() if fork else None),
        )

    def submit(self, run: RunDef) -> cf.Future[RunResult]:
        """Queue the run."""
        try:
            return self._pool.submit(execute_run, self._spec, run)
        except cf.BrokenExecutor as exc:
            msg = f'the worker pool broke ({exc}); finished runs are kept: run the sweep again to resume'
            raise SweepError(msg) from None

    def wait(self, futures: Iterable[Any], timeout: float) -> set[Any]:
        """Return the finished futures."""
        done, _ = cf.wait(list(futures), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return set(done)

    def outcome(self, future: cf.Future[RunResult], run: RunDef) -> RunResult:
        """Return the run's result.

        Raises:
            SweepError: A worker process died (the pool is then broken).
        """
        try:
            return future.result()
        except cf.BrokenExecutor as exc:
            msg = (f'a worker process died during run {run.number} or another one ({exc}); '
                   'finished runs are kept: run the sweep again to resume')
            raise SweepError(msg) from None

    def close(self, *, cancel: bool) -> None:
        """Shut the pool down (running runs finish first)."""
        self._pool.shutdown(wait=True, cancel_futures=cancel)


REFRESH_S = 5.0
"""How often a Dask backend asks the scheduler how many worker threads it has, s."""


def _probe() -> tuple[str, bool]:
    from ..core.jit import ENABLED

    return __version__, ENABLED


class DaskBackend:
    """Runs on a dask.distributed cluster."""

    def __init__(self, spec: SweepSpec, address: str, *, report: Any = None) -> None:
        """Connect to the scheduler at address and hand the spec to the workers.

        Raises:
            SweepError: dask.distributed is missing, the scheduler cannot be reached, or its workers
                cannot import crane_wind_sim.
        """
        try:
            import distributed
        except ImportError:
            msg = "--scheduler needs dask.distributed: pip install 'dask[distributed]' (see requirements.txt)"
            raise SweepError(msg) from None
        self._d = distributed
        try:
            # How long it tries: dask's config distributed.comm.timeouts.connect (30 s).
            self._client = distributed.Client(address, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            msg = f'cannot reach the Dask scheduler at {address}: {exc}'
            raise SweepError(msg) from None
        try:
            self._client.wait_for_workers(1, timeout=60)
            version, jit = self._client.submit(_probe, pure=False).result(timeout=120)
        except Exception as exc:  # noqa: BLE001 - whatever the cluster raises, it cannot run the sweep
            self._client.close()
            msg = f'the workers of the Dask cluster at {address} cannot run crane_wind_sim: {type(exc).__name__}: {exc}'
            raise SweepError(msg) from None
        if report is not None and version != __version__:
            report(f'warning: the cluster runs crane_wind_sim {version}, this process {__version__}: '
                   'the table may differ from a local run')
        if report is not None and not jit:
            report('warning: the cluster workers run without numba (about fifty times slower)')
        self._key = f'crane-wind-sim-sweep-{spec.digest[:16]}'
        self._spec = self._client.scatter(spec, broadcast=True, hash=False)
        self._threads = max(1, int(sum(self._client.nthreads().values())))
        self._counted = time.monotonic()
        self._submitted: dict[str, Any] = {}  # released when their results are read
        self.description = f'the Dask cluster at {address} ({self._threads} worker threads now)'

    @property
    def workers(self) -> int:
        """Return the cluster's worker threads (asked again every REFRESH_S: workers may join or leave)."""
        now = time.monotonic()
        if now - self._counted > REFRESH_S:
            self._counted = now
            self._threads = max(1, int(sum(self._client.nthreads().values())))
        return self._threads

    def submit(self, run: RunDef) -> Any:
        """Submit the run as a task."""
        key = f'{self._key}-{run.number}'
        future = self._client.submit(execute_run, self._spec, run, key=key, pure=False, retries=0)
        self._submitted[str(future.key)] = future
        return future

    def wait(self, futures: Iterable[Any], timeout: float) -> set[Any]:
        """Return the finished futures."""
        futures = list(futures)
        try:
            with self._client.as_current():
                done, _ = self._d.wait(futures, timeout=timeout, return_when='FIRST_COMPLETED')
        except TimeoutError:
            return set()
        return set(done)

    def outcome(self, future: Any, run: RunDef) -> RunResult:
        """Return the run's result; a run that killed its workers is a failed run.

        Raises:
            SweepError: The cluster cancelled the task or lost the connection.
        """
        self._submitted.pop(future.key, None)
        try:
            result: RunResult = future.result()
            return result
        except self._d.KilledWorker as exc:
            return RunResult(run.number, run.seed, 'failed', None, f'KilledWorker: {exc}')
        except Exception as exc:  # noqa: BLE001 - the cluster's errors end the sweep, resumable
            msg = (f'the Dask cluster failed run {run.number}: {type(exc).__name__}: {exc}; '
                   'finished runs are kept: run the sweep again to resume')
            raise SweepError(msg) from None

    def close(self, *, cancel: bool) -> None:
        """Disconnect (the cluster stays up); cancel what is pending if cancel."""
        try:
            pending = [f for f in self._submitted.values() if not f.done()]
            if cancel and pending:
                self._client.cancel(pending, force=True)
        finally:
            self._client.close()


def make_backend(
    spec: SweepSpec, *, workers: int | None = None, scheduler: str | None = None,
    in_process: bool | None = None, report: Any = None,
) -> Backend:
    """Return the backend asked for: a Dask cluster given a scheduler, else local processes.

    Args:
        spec: The sweep.
        workers: Local worker processes (default: every core this process may use).
        scheduler: Address of a Dask scheduler (tcp://host:8786).
        in_process: Run here rather than in a pool (default: when workers is 1).
        report: Called with warnings.
    """
    if scheduler is not None:
        return DaskBackend(spec, scheduler, report=report)
    n = local_cores() if workers is None else workers
    if n < 1:
        msg = f'workers must be at least 1, got {n}'
        raise SweepError(msg)
    if in_process if in_process is not None else n == 1:
        return SerialBackend(spec)
    return ProcessBackend(spec, n)
