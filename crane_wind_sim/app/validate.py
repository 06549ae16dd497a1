"""crane-wind-sim validate: a bag re-simulated from its inputs and compared with its recorded outputs (docs/bags.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .options import PROG, numeric


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the validate subcommand."""
    from ..bag.validate import DEFAULT_TOLERANCE_PCT, TimeBase

    p = sub.add_parser(
        'validate', help='re-simulate a bag from its inputs and compare with its recorded outputs',
        description='Re-simulate from the inputs in the bag with the parameters recorded in it (then '
        '--params and -p on top), compare with the recorded load/pose (or --reference), rope/tension and '
        "joint_states, print RMS and maximum errors and the percentage variation of X (the paper's "
        'Fig. 10), draw overlay plots, and exit 1 if a maximum error is above its limit (2 on a bad bag or '
        'bad parameters). A bag recorded from the node with its ~/applied/* topics (record takes them by '
        'default) replays exactly: the same inputs at the same ticks; others replay approximately, placed by '
        'receive time, and the report says which. Scales: position against the swing (the largest '
        'peak-to-peak range of the load relative to the boom tip, at least 1 mm), orientation in degrees '
        'against the largest recorded rotation (at least 1 deg), tension against the weight m g, each joint '
        "against its recorded range (at least 0.01). With --against GOLDEN the bag's recorded run is "
        'compared with another recorded run on the same scales (taken from GOLDEN) instead.',
    )
    p.add_argument('bag', type=Path, help='the bag (from simulate, or recorded from the node)')
    p.add_argument('--against', type=Path, default=None, metavar='GOLDEN',
                   help='compare the recorded run with the run recorded in GOLDEN (a regression test of a '
                   'controller against its golden bag) at the stamps both have; no re-simulation')
    p.add_argument('--params', action='append', type=Path, default=[], metavar='FILE',
                   help='ROS 2 parameter file applied over the recorded parameters, repeatable')
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='parameter override, repeatable')
    p.add_argument('--tolerance', type=numeric('--tolerance', low=0.0, high=1.0e6, unit=' %'),
                   default=DEFAULT_TOLERANCE_PCT, metavar='PCT',
                   help="pass limit: each maximum error in percent of its quantity's scale "
                   f'(default: {DEFAULT_TOLERANCE_PCT:g})')
    p.add_argument('--tolerance-position', type=numeric('--tolerance-position', low=0.0, high=1.0e9, unit=' m'),
                   default=None, metavar='M',
                   help='pass limit of the position error in metres, instead of the percentage')
    p.add_argument('--tolerance-angle', type=numeric('--tolerance-angle', low=0.0, high=1.0e9, unit=' deg'),
                   default=None, metavar='DEG',
                   help='pass limit of the orientation error in degrees, instead of the percentage')
    p.add_argument('--tolerance-tension', type=numeric('--tolerance-tension', low=0.0, high=1.0e9, unit=' N'),
                   default=None, metavar='N',
                   help='pass limit of the rope force error in newtons, instead of the percentage')
    p.add_argument('--exact', action='store_true',
                   help='pass only if the bag replays exactly and reproduces the run (position 1e-9 m, '
                   'orientation 1e-7 deg, tension 1e-6 N, joints 1e-9)')
    p.add_argument('--reference', default=None, metavar='TOPIC',
                   help='compare against measured load poses on TOPIC (PoseStamped, PointStamped, ...) '
                   'instead of load/pose')
    p.add_argument('--time-base', choices=[b.value for b in TimeBase], default=TimeBase.AUTO.value,
                   help="when the inputs take effect: applied (the node's ~/applied/* topics: exact), log "
                   '(log time is sim time), receive (recorded from the live node, approximate), bag-start '
                   '(no simulator outputs); default: auto, applied where the bag allows it')
    p.add_argument('--namespace', default='/', help="the simulator node's namespace in the bag (default: /)")
    p.add_argument('--plots', type=Path, default=None, metavar='DIR',
                   help='directory of the overlay PNGs (default: <bag>_validation beside the bag)')
    p.add_argument('--no-plots', action='store_true', help='draw no plots')
    p.add_argument('--no-wind-alignment', action='store_true',
                   help="receive time base: keep wind inputs at their receive-time tick instead of the tick "
                   "at which the node's recorded load/wind shows them")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate a bag; print the report; return 0 if it passes, 1 if not."""
    from ..bag.validate import Tolerances, compare_runs, format_report
    from ..bag.validate import validate as run_validation

    tolerances = Tolerances(args.tolerance, args.tolerance_position, args.tolerance_angle, args.tolerance_tension)
    plots = None if args.no_plots else (args.plots or args.bag.parent / f'{args.bag.name}_validation')
    if args.against is not None:
        report = compare_runs(args.bag, args.against, params=args.params, overrides=args.param,
                              tolerances=tolerances, namespace=args.namespace, plots=plots)
    else:
        report = run_validation(
            args.bag, params=args.params, overrides=args.param, tolerances=tolerances,
            reference=args.reference, time_base=args.time_base,
            namespace=args.namespace, plots=plots, align_wind=not args.no_wind_alignment,
            progress=lambda text: print(f'{PROG}: {text}', file=sys.stderr, flush=True),
        )
    print(format_report(report))
    if args.exact and not report.reproduced:
        print(f'{PROG}: validate --exact: the bag did not replay exactly'
              + ('' if report.exact_inputs else f' ({report.why_approximate or "approximate time base"})'),
              file=sys.stderr)
        return 1
    return 0 if report.passed else 1
