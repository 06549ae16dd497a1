"""crane-wind-sim precompile: the core's machine code into numba's cache (crane_wind_sim/precompile.py)."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the precompile subcommand."""
    p = sub.add_parser('precompile', help="compile the core ahead of its first use (numba's cache beside the modules)",
                       description="Compile the core's numba functions once, so that the node's first start takes "
                       "a second instead of compiling for half a minute (dev/bootstrap and a colcon build do it; "
                       "run it after a pip install).")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compile the core; return the precompile's exit code."""
    from ..precompile import main

    return main()
