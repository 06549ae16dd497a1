"""crane-wind-sim fmu: an FMI 2.0 co-simulation FMU of the simulator (design/fmu/)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..design.fmu.build import build_fmu


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the fmu subcommand."""
    p = sub.add_parser(
        'fmu', help='build an FMI 2.0 co-simulation FMU of the simulator (for co-simulation tools)',
        description='Build an FMI 2.0 co-simulation FMU (pythonfmu): inputs the joint velocity commands and the '
        "wind vector, outputs the load's pose, Bryant angles, rope tension and joint positions, the parameters "
        'of --params/-p baked in and settable as FMU parameters. See docs/controller-design.md.',
    )
    p.add_argument('out', type=Path, metavar='OUT.fmu', help='the FMU file to write')
    p.add_argument('--params', action='append', type=Path, default=[], metavar='FILE',
                   help='ROS 2 parameter file (/**/crane_wind_sim: ros__parameters:), repeatable, in order')
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='parameter override, as ros2 run ... -p NAME:=VALUE; repeatable')
    p.add_argument('--overwrite', action='store_true', help='replace an existing FMU')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the FMU of the parsed arguments; print its path."""
    path = build_fmu(args.out, param_files=args.params, overrides=args.param, overwrite=args.overwrite)
    print(path)
    return 0
