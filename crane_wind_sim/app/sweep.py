"""crane-wind-sim sweep: many runs over grids and distributions, on local cores or a Dask cluster."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .options import PROG, numeric


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the sweep subcommand."""
    p = sub.add_parser(
        'sweep', help='run many simulations over grids and distributions of wind, load, rope and cycle',
        description='Run the runs of a sweep spec (see examples/sweep_crane_cycle.yaml) on all local cores, '
        'or on a Dask cluster with --scheduler, driving the core directly; write a journal of finished runs '
        '(runs.jsonl), a table with one row a run (results.csv) and summary plots into --out. The same spec '
        'gives the same table wherever it ran. Run again on the same --out, it resumes: finished runs are not '
        'redone. Exit 0 when every run succeeded, 1 when some failed, 2 on a bad spec, 130 when interrupted.',
    )
    p.add_argument('spec', type=Path, help='the sweep spec (YAML)')
    p.add_argument('--out', type=Path, default=None, metavar='DIR',
                   help="the sweep's directory (default: out/sweep_<name>)")
    p.add_argument('--workers', type=numeric('--workers', low=1, high=4096, integer=True), default=None, metavar='N',
                   help='local worker processes (default: every core; 1 runs in this process)')
    p.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='run on the dask.distributed cluster whose scheduler is at ADDRESS (tcp://host:8786); '
                   'its workers need crane_wind_sim installed (and --nthreads 1: a run holds the GIL)')
    p.add_argument('--fresh', action='store_true', help='discard the results already in --out and start over')
    p.add_argument('--retry-failed', action='store_true', help='run again the runs that failed before')
    p.add_argument('--no-plots', action='store_true', help='draw no plots')
    p.add_argument('--dry-run', action='store_true', help='check the spec and list its runs; run nothing')
    p.add_argument('--quiet', action='store_true', help='no progress lines (failed runs are still reported)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run or resume a sweep; print its summary; return 0 if every run succeeded, 1 if not."""
    from ..sweep import load_spec, run_defs, run_sweep, summary_lines
    from ..sweep.runs import describe

    def say(text: str) -> None:
        print(f'{PROG}: sweep: {text}', file=sys.stderr, flush=True)

    spec = load_spec(args.spec)
    if args.dry_run:
        axes = ', '.join(f'{n} ({len(f.values)})' for n, f in spec.axes) or 'none'
        print(f'{spec.name}: {spec.total} runs = {spec.points} grid points x {spec.runs}; axes: {axes}; '
              f'{spec.warmup:g} s warm-up + {spec.duration:g} s each; digest {spec.digest[:16]}')
        for listed in run_defs(spec, iter(range(min(spec.total, 10)))):
            print(f'  run {listed.number}: {describe(listed)}')
        if spec.total > 10:
            print(f'  ... {spec.total - 10} more')
        return 0
    out = args.out or Path('out') / f'sweep_{spec.name}'
    quiet = args.quiet

    def report(text: str) -> None:
        if not quiet or ' failed (' in text or text.startswith(('warning', 'interrupted')):
            say(text)

    summary = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler, fresh=args.fresh,
                        retry_failed=args.retry_failed, plots=not args.no_plots, report=report)
    for line in summary_lines(summary.rows):
        print(line)
    print(f'table: {summary.table}')
    for figure in summary.plots:
        print(f'plot: {figure}')
    if not quiet:
        rate = summary.executed / max(summary.elapsed, 1e-9)
        say(f'{summary.executed} runs in {summary.elapsed:.1f} s ({rate:.2f} runs/s), '
            f'{summary.skipped} already done; wrote {summary.out}')
    return 0 if summary.failed == 0 else 1
