"""Speed and accuracy of the core on paper-crane-cycle: a work-precision table (prints, asserts nothing).

    .venv/bin/python benchmarks/core_bench.py [--rate 100] [--duration 40]

For each tolerance setting: wall time and real-time factor tick by tick (Simulation.advance, as the
node steps) and in compiled blocks (offline.batches, as simulate and sweeps run; best of 5, wall
and CPU, and whether its trajectory is the per-tick one bit for bit), and the largest
centre-of-mass distance from a reference run of the same model and inputs integrated by scipy's DOP853 at rtol 1e-12.
Then the same right-hand side integrated by scipy.integrate.solve_ivp (RK45, DOP853) piece by
piece, at the loosest tolerance of a sweep that keeps the centre of mass within 0.1 mm, beside
the core's fastest setting within 0.1 mm. MuJoCo at equal accuracy: benchmarks/mujoco_bench.py.
"""

from __future__ import annotations

import argparse

import numpy as np
from reference import (
    TOLERANCES,
    batched_trajectory,
    load_scenario,
    max_distance,
    reference,
    scipy_integrator,
    trajectory,
)

ACCURACY = 1e-4
"""The accuracy the comparison is made at: centre of mass within 0.1 mm of the reference, m."""
ANCHOR_PER_TICK = '515-529x'
"""The core's real-time factor at 0.1 mm, tick by tick, before issue 15 (this machine)."""
TARGET = 2000.0
"""The real-time factor wanted at 0.1 mm in compiled blocks (issue 15)."""
SCIPY_RTOLS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
"""The sweep of solve_ivp's rtol (atol = rtol / 100) for the loosest within ACCURACY."""


def main() -> None:
    """Print the work-precision table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=100.0)
    parser.add_argument('--duration', type=float, default=40.0)
    args = parser.parse_args()
    scenario = load_scenario('paper-crane-cycle', rate=args.rate, duration=args.duration)
    base, inputs, duration_ns = scenario
    trajectory(base, inputs, round(0.1 * 1e9))  # load the compiled code before timing
    ref = reference(scenario)
    print(f'paper-crane-cycle, {args.duration:g} s at {args.rate:g} Hz; reference DOP853 rtol 1e-12: {ref.wall:.1f} s wall')
    print(f'{"rtol":>8} {"atol":>8} {"wall s":>8} {"x real time":>12} {"batched s":>10} {"x batched":>10} '
          f'{"x (CPU)":>8} {"same bits":>9} {"evals/tick":>11} {"max CoM err m":>14}')
    best = None
    best_batched = None
    best_cpu = None
    for rtol, atol in TOLERANCES:
        values = dict(base, **{'integrator.rtol': rtol, 'integrator.atol': atol})
        result = trajectory(values, inputs, duration_ns)
        runs = [batched_trajectory(values, inputs, duration_ns) for _ in range(5)]
        batched = min(runs, key=lambda r: r.wall)
        cpu = min(r.cpu for r in runs)
        same = np.array_equal(batched.positions, result.positions)
        err = max_distance(result.positions, ref.positions)
        ticks = len(result.positions)
        print(f'{rtol:8.0e} {atol:8.0e} {result.wall:8.3f} {args.duration / result.wall:12.1f} '
              f'{batched.wall:10.4f} {args.duration / batched.wall:10.1f} {args.duration / cpu:8.0f} '
              f'{"yes" if same else "NO":>9} '
              f'{result.evaluations / ticks:11.1f} {err:14.3e}')
        if err <= ACCURACY and (best is None or result.wall < best):
            best = result.wall
        if err <= ACCURACY and (best_batched is None or batched.wall < best_batched):
            best_batched = batched.wall
        if err <= ACCURACY and (best_cpu is None or cpu < best_cpu):
            best_cpu = cpu
    if best is not None and best_batched is not None and best_cpu is not None:
        print(f'fastest within {ACCURACY * 1e3:g} mm: {args.duration / best:.0f}x tick by tick '
              f'(anchor {ANCHOR_PER_TICK} before issue 15), {args.duration / best_batched:.0f}x in compiled blocks, '
              f'{args.duration / best_cpu:.0f}x of CPU time (>= {TARGET:g}x wanted)')
    if best is None:
        print('no setting of the core within 0.1 mm')
        return

    print(f'\nscipy.integrate.solve_ivp on the same right-hand side, piece by piece, within {ACCURACY * 1e3:g} mm:')
    print(f'{"method":>8} {"rtol":>8} {"wall s":>8} {"x real time":>12} {"evals/tick":>11} {"max CoM err m":>14} '
          f'{"wall / core":>12}')
    for method in ('RK45', 'DOP853'):
        for rtol in SCIPY_RTOLS:
            result = trajectory(base, inputs, duration_ns, integrator=scipy_integrator(method, rtol, rtol * 1e-2))
            err = max_distance(result.positions, ref.positions)
            if err <= ACCURACY:
                ticks = len(result.positions)
                print(f'{method:>8} {rtol:8.0e} {result.wall:8.3f} {args.duration / result.wall:12.1f} '
                      f'{result.evaluations / ticks:11.1f} {err:14.3e} {result.wall / best:12.1f}')
                break
        else:
            print(f'{method:>8}  not within {ACCURACY * 1e3:g} mm at rtol {SCIPY_RTOLS[-1]:g}')


if __name__ == '__main__':
    main()
