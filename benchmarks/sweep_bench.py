"""Sweep throughput: runs per second of the crane cycle on 1 and 2 local workers, and cost per simulated second.

    .venv/bin/python benchmarks/sweep_bench.py            # about two minutes on two cores
    .venv/bin/python benchmarks/sweep_bench.py --runs 48  # more runs per worker count

The runs are those of examples/sweep_crane_cycle.yaml: the paper's crane (Table 2) through its
40-s working cycle plus 20 s of residual swing, at 100 Hz, under Kaimal turbulence and a gust,
the metrics sampled at 20 Hz. Throughput counts whole runs, worker start-up included ("wall") and
from the first result to the last ("steady"), best of a few sweeps interleaved between the worker
counts, with the CPU time the workers spent per run. The cost of one run is timed in this process
for growing durations (the cycle, then turbulent wind with the crane at rest) and fitted as
a + b * duration. The machine is shared: wall timings move by tens of percent from one call to the
next when others use its cores; the CPU times much less.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from crane_wind_sim.sweep import RunResult, parse_spec, run_def, run_sweep, simulate_run
from crane_wind_sim.sweep.backends import local_cores
from crane_wind_sim.sweep.simulate import warm_up

ANCHOR_RUN_CPU = '0.20-0.40'
"""CPU seconds of one 60-s run before the runs went in compiled blocks (issue 15, this machine)."""
TARGET_RUN_CPU = 0.05


def _doc(runs: int, duration: float, sample_rate_hz: float = 20.0) -> dict[str, Any]:
    return {
        'name': 'bench', 'seed': 7, 'runs': runs, 'duration': duration, 'cycle': 'paper',
        'base': {'scenario': 'paper-crane-cycle'},
        'metrics': {'sample_rate_hz': sample_rate_hz},
        'parameters': {
            'wind.mean': {'weibull': [2.0, 9.0]}, 'wind.turbulence': 'B',
            'gust.amplitude': {'uniform': [0.0, 8.0]}, 'gust.start': {'uniform': [0.0, 40.0]},
            'rope.length': {'uniform': [3.0, 9.0]},
        },
    }


class Throughput(NamedTuple):
    """One timed sweep."""

    wall: float
    """Runs per second, worker start-up included."""
    steady: float
    """Runs per second from the first result to the last."""
    cpu_per_run: float
    """CPU seconds the workers spent per run."""


def throughput(runs: int, workers: int) -> Throughput:
    """Time runs cycle runs on workers local processes."""
    spec = parse_spec(_doc(runs, 60.0))
    stamps: list[float] = []

    def stamp(_result: RunResult) -> None:
        stamps.append(time.perf_counter())

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        summary = run_sweep(spec, Path(out), workers=workers, in_process=False, plots=False, on_result=stamp)
        wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the pool's workers have been joined
    assert summary.ok == runs, summary.rows
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    steady = (len(stamps) - 1) / (stamps[-1] - stamps[0]) if len(stamps) > 1 else float('nan')
    return Throughput(runs / wall, steady, cpu / runs)


def cost(duration: float, sample_rate_hz: float = 20.0, repeats: int = 3) -> tuple[float, float]:
    """Return the best (wall s, CPU s) of repeats runs of the given simulated duration, in this process."""
    spec = parse_spec(_doc(1, duration, sample_rate_hz))
    run = run_def(spec, 0)
    wall = cpu = float('inf')
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        simulate_run(spec, run)
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return wall, cpu


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=24, help='runs per timed sweep (default 24)')
    parser.add_argument('--repeats', type=int, default=3, help='timed sweeps per worker count (default 3)')
    args = parser.parse_args()
    load = os.getloadavg()[0] if hasattr(os, 'getloadavg') else float('nan')
    print(f'{local_cores()} cores, load average {load:.2f} at the start')
    warm_up()

    print(f'\nthe crane cycle, 60 s simulated a run (40 s cycle + 20 s), 100 Hz, metrics at 20 Hz; {args.runs} runs,'
          f' best of {args.repeats} (interleaved)')
    print(f'{"workers":>8} {"runs/s wall":>12} {"runs/s steady":>14} {"CPU s/run":>10} {"x real time":>12}')
    timings: dict[int, list[Throughput]] = {1: [], 2: []}
    for _ in range(args.repeats):
        for workers in timings:
            timings[workers].append(throughput(args.runs, workers))
    for workers, got in timings.items():
        wall = max(t.wall for t in got)
        steady = max(t.steady for t in got)
        cpu = float(np.median([t.cpu_per_run for t in got]))
        print(f'{workers:>8} {wall:>12.2f} {steady:>14.2f} {cpu:>10.3f} {60.0 * wall:>12.0f}')

    fast = cost(60.0)[1]
    print(f'\none 60-s run in this process: {fast:.3f} CPU s in blocks of the kernel '
          f'(anchor: {ANCHOR_RUN_CPU} CPU s before issue 15, <= {TARGET_RUN_CPU:g} wanted)')

    print('\none run in this process, by simulated duration (the cycle, then the crane at rest in turbulence)')
    print(f'{"sim s":>8} {"wall s":>9} {"CPU s":>9} {"CPU ms per sim s":>17}')
    durations = np.array([50.0, 100.0, 200.0, 400.0, 800.0])
    costs = [cost(d) for d in durations]
    cpus = np.array([c for _, c in costs])
    for d, (w, c) in zip(durations, costs):
        print(f'{d:>8.0f} {w:>9.3f} {c:>9.3f} {1e3 * c / d:>17.2f}')
    b, a = np.polyfit(durations, cpus, 1)
    print(f'fit (CPU): {a * 1e3:.0f} ms + {b * 1e3:.2f} ms per simulated second '
          f'({1.0 / b:.0f}x real time beyond the fixed cost)')
    _, every_tick = cost(200.0, sample_rate_hz=100.0)
    print(f'metrics sampled every tick (100 Hz) instead of 20 Hz, 200 s: {every_tick:.3f} CPU s '
          f'({every_tick / cpus[2]:.2f}x)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
