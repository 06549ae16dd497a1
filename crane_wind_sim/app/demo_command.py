"""crane-wind-sim demo: the main job (demo.py) on the command line, live or --offline."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Literal

from ..bag.simulate import MAX_DURATION_S, SimulateOptions
from ..errors import CliError, LaunchError
from ..scenarios.builtin import DEFAULT_SCENARIO
from ..visualisation.view import DEFAULT_PORT
from .demo import ANIMATION, ANIMATION_SPEED, WIND_OFFSET_S, DemoOptions, summary
from .demo import run as run_demo
from .options import numeric, say


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the demo subcommand."""
    p = sub.add_parser(
        'demo', help="the main job: the paper's working cycle on the live node under real gusts (out/)",
        description="Run the whole stack as a user does: start the simulator node, replay the shipped "
        "crane-scale-gust anemometer bag into it (play), drive the crane through the paper's working "
        'cycle (cycle_publisher), record a bag (record), validate it and draw the plots; all under OUT. '
        'About a minute. --offline runs the paper-crane-cycle scenario offline instead (seconds).',
    )
    p.add_argument('--out', type=Path, default=Path('out'), help='output directory (default: out)')
    p.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--offline', action='store_true',
                   help='simulate the paper-crane-cycle scenario offline and plot it (no ROS graph)')
    p.add_argument('--rate', type=numeric('--rate', low=0.0, high=20.0, low_open=True, smallest=1e-3),
                   default=1.0, metavar='X',
                   help="the node's real-time factor and the player's rate (default: 1, real time)")
    p.add_argument('--wind-bag', type=Path, default=None, metavar='BAG',
                   help='wind bag to replay (default: the shipped anemometer_2012_06_07_crane_gusts)')
    p.add_argument('--wind-offset', type=numeric('--wind-offset', low=0.0, high=MAX_DURATION_S, unit=' s'),
                   default=WIND_OFFSET_S, metavar='S',
                   help=f'where the wind starts in the bag, s (default: {WIND_OFFSET_S:g}, gusts to 18 m/s)')
    p.add_argument('--anti-sway', action='store_true',
                   help='put the anti_sway controller between the cycle and the crane (shaped slew)')
    p.add_argument('--domain-id', type=numeric('--domain-id', low=0, high=232, integer=True), default=None,
                   metavar='ID',
                   help='ROS domain (default: ROS_DOMAIN_ID if set, else a free one, printed)')
    p.add_argument('--view', nargs='?', type=numeric('--view', low=1, high=65535, integer=True), const=DEFAULT_PORT,
                   default=None, metavar='PORT',
                   help=f'also serve the run to Foxglove on ws://localhost:PORT (crane-wind-sim view; '
                   f'default {DEFAULT_PORT})')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the main job live (or, with --offline, the paper's crane cycle offline); return the exit code."""
    if args.offline:
        _offline(args.out, args.storage)
        return 0
    return _live(args)


def _live(args: argparse.Namespace) -> int:
    """Run the live demo; print the validation and where the outputs are; 0 if it validated, else 1."""
    options = DemoOptions(
        out=args.out, storage=args.storage, rate=args.rate, wind_bag=args.wind_bag,
        wind_offset_s=args.wind_offset, anti_sway=args.anti_sway, domain_id=args.domain_id,
        view_port=args.view,
    )

    try:
        result = run_demo(options, log=say)
    except LaunchError as exc:
        lines = str(exc).splitlines() or [type(exc).__name__]
        for line in lines[1:]:  # the tail of the failing process's log
            print(line, file=sys.stderr)
        msg = f'demo: {lines[0]} (the logs of every process: {args.out}/live-crane-cycle_logs)'
        raise CliError(msg) from None
    print(result.report)
    for line in summary(result):
        say(line)
    return 0 if result.passed else 1


def _offline(out_dir: Path, storage: Literal['mcap', 'sqlite3']) -> None:
    """Run the paper's crane cycle offline, then plot and animate it."""
    from .plot import draw
    from .simulate import simulate

    bag = simulate(SimulateOptions(scenario=DEFAULT_SCENARIO, out=out_dir / DEFAULT_SCENARIO, storage=storage,
                                   overwrite=True, markers=True))
    plots_dir = out_dir / f'{DEFAULT_SCENARIO}_plots'
    plots = draw(bag, plots_dir, animate=plots_dir / ANIMATION, speed=ANIMATION_SPEED, fps=10.0)
    say(f'bag {bag}, {len(plots) - 1} plots and {ANIMATION} in {plots_dir}')
