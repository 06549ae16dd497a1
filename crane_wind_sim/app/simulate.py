"""crane-wind-sim simulate: the simulation offline, from input bags to an output bag."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..bag.simulate import MAX_DURATION_S, SimulateOptions
from ..bag.simulate import simulate as run_simulation
from ..bag.writer import COMPRESSIONS
from ..scenarios.builtin import DEFAULT_SCENARIO, SCENARIOS
from .options import numeric, say, warn


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the simulate subcommand."""
    p = sub.add_parser('simulate', help='run the simulation offline, from input bags to an output bag')
    add_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run simulate with parsed arguments."""
    simulate(options(args), quiet=args.quiet)
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add simulate's arguments to p."""
    p.add_argument('--scenario', choices=sorted(SCENARIOS), default=None,
                   help=f'built-in scenario: its parameter file, input bag and duration (default: {DEFAULT_SCENARIO} '
                   'when neither --params nor --inputs is given)')
    p.add_argument('--params', action='append', type=Path, default=[], metavar='FILE',
                   help='ROS 2 parameter file (/**/crane_wind_sim: ros__parameters:), repeatable, in order')
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='parameter override, as ros2 run ... -p NAME:=VALUE; repeatable')
    p.add_argument('--inputs', action='append', type=Path, default=[], metavar='BAG',
                   help='bag of wind and joint-command messages on the input topics, repeatable')
    p.add_argument('--duration', type=numeric('--duration', low=0.0, high=MAX_DURATION_S, low_open=True,
                                              smallest=1e-3, unit=' s'),
                   default=None, metavar='S', help='sim seconds')
    p.add_argument('--out', type=Path, default=None, metavar='BAG', help='output bag (default: out/<scenario>)')
    p.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    p.add_argument('--overwrite', action='store_true', help='replace an existing output bag')
    p.add_argument('--quiet', action='store_true', help='no progress')
    p.add_argument('--markers', action='store_true',
                   help='also write ~/markers (RViz/Foxglove MarkerArray) at markers.rate_hz of sim time')
    p.add_argument('--output-rate', type=numeric('--output-rate', low=0.0, high=1.0e6, low_open=True, smallest=1e-3,
                                                 unit=' Hz'), default=None, metavar='HZ',
                   help='record the outputs at HZ of sim time (the first tick of each period; default: every tick)')
    p.add_argument('--compression-format', choices=COMPRESSIONS, default=None,
                   help='compress the MCAP chunks (read back by ros2 bag, rosbags and mcap; default: none)')
    wind_arguments(p)


def wind_arguments(p: argparse.ArgumentParser) -> None:
    """Add --wind and its help."""
    from ..scenarios.wind_spec import SPEC_HELP

    p.add_argument('--wind', default=None, metavar='SPEC',
                   help='wind source (see below) on the anemometer topics, replacing the wind of the '
                   'input bags, e.g. eog:mean=10,gust=6,start=5')
    p.epilog = SPEC_HELP
    p.formatter_class = argparse.RawDescriptionHelpFormatter


def options(args: argparse.Namespace) -> SimulateOptions:
    """Return the SimulateOptions of parsed simulate arguments."""
    return SimulateOptions(
        scenario=args.scenario, params=tuple(args.params), overrides=tuple(args.param), inputs=tuple(args.inputs),
        duration_s=args.duration, out=args.out, storage=args.storage, overwrite=args.overwrite,
        markers=args.markers, wind=args.wind, output_rate_hz=args.output_rate, compression=args.compression_format,
    )


def simulate(options: SimulateOptions, *, quiet: bool = False) -> Path:
    """Run the offline simulation; report progress and warnings on stderr; return the output bag."""
    result = run_simulation(options, log=None if quiet else say, warn=warn)
    if not quiet:
        wall = result.wall_s
        speed = result.duration_s / max(wall, 1e-9)
        say(f'{result.duration_s:g} s simulated in {wall:.2f} s ({speed:.0f}x real time), wrote {result.out}')
    return result.out
