"""crane-wind-sim record: topics to a bag, or the recovery of a killed recording."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .. import config
from ..errors import CliError
from .options import PROG, numeric, ros_errors


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the record subcommand."""
    p = sub.add_parser(
        'record', help="record topics to a bag (default: the node's inputs and outputs)",
        description='Record topics (raw CDR) to a rosbag2 bag, MCAP by default, metadata version 9 with '
        "the publishers' offered QoS, and the simulator node's parameters. Topics are subscribed when "
        'their first publisher appears. Ctrl-C or SIGTERM closes the bag complete; a killed recorder '
        'loses at most the messages of its last flush interval: recover the rest with --recover BAG.',
    )
    p.add_argument('topics', nargs='*', metavar='TOPIC',
                   help="absolute topic names (default: the node's inputs, outputs and applied inputs, /clock, "
                   '/diagnostics)')
    p.add_argument('-a', '--all', action='store_true', dest='all_topics',
                   help='record every published topic (but /rosout and /parameter_events)')
    p.add_argument('-o', '--output', '--out', type=Path, default=None, metavar='BAG', dest='output',
                   help='bag directory (default: rosbag2_YYYY_MM_DD-HH_MM_SS)')
    p.add_argument('-s', '--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--flush-interval', type=numeric('--flush-interval', low=0.0, high=1.0e6, low_open=True,
                                                    smallest=1e-3, unit=' s'),
                   default=1.0, metavar='S',
                   help='longest time between flushes: the most a killed recorder loses (default: 1.0 s)')
    p.add_argument('--use-sim-time', action='store_true',
                   help='log times from /clock (sim time) instead of the receive time; waits for /clock')
    p.add_argument('--clock-wait', type=numeric('--clock-wait', low=0.0, high=1.0e6, unit=' s'),
                   default=10.0, metavar='S',
                   help='with --use-sim-time: how long to wait for the first /clock (default: 10 s)')
    p.add_argument('--namespace', default='/', help="the simulator node's namespace (default: /)")
    p.add_argument('--node', default=config.NODE_NAME,
                   help=f"the simulator node's name, for its parameters and ~/ topics (default: {config.NODE_NAME})")
    p.add_argument('--duration', type=numeric('--duration', low=0.0, high=1.0e9, low_open=True, smallest=1e-3,
                                              unit=' s'),
                   default=None, metavar='S', help='stop after S seconds (wall time)')
    p.add_argument('--overwrite', action='store_true', help='replace an existing bag')
    p.add_argument('--recover', type=Path, default=None, metavar='BAG',
                   help='instead of recording: rewrite a killed recording complete with all it flushed')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Record topics until Ctrl-C, SIGTERM or --duration; or recover a killed recording."""
    if args.recover is not None:
        from ..bag.recover import recover

        if args.topics or args.output is not None or args.all_topics:
            msg = '--recover BAG takes no topics, --all or --output'
            raise CliError(msg)
        got = recover(args.recover)
        print(f'{PROG}: recovered {got.path}: {got.messages} messages on {got.topics} topics',
              file=sys.stderr)
        return 0
    if args.all_topics and args.topics:
        msg = 'give topics or --all, not both'
        raise CliError(msg)
    out = args.output or Path(time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S'))
    if (out.exists() or out.is_symlink()) and not args.overwrite:
        msg = f'{out}: exists already (--overwrite replaces a bag)'
        raise CliError(msg)
    with ros_errors():
        from ..bag.record import RecordOptions
        from ..bag.record import record as run_recorder

        run_recorder(RecordOptions(
            out=out, topics=tuple(args.topics), all_topics=args.all_topics, storage=args.storage,
            flush_interval_s=args.flush_interval, use_sim_time=args.use_sim_time,
            namespace=args.namespace, node=args.node, duration_s=args.duration,
            overwrite=args.overwrite, clock_wait_s=args.clock_wait,
        ))
    return 0
