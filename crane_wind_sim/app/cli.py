"""The `crane-wind-sim` command: its parser and its dispatch; each subcommand is a module of app/.

A subcommand's module has add_parser(sub), which adds its parser and registers its run(args)
with set_defaults(func=run); main() parses and calls it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .. import process
from ..errors import CraneSimError, one_line
from ..package import __version__
from . import demo_command, fmu, play, plot, precompile, record, simulate, sweep, urdf, validate, view
from .options import PROG, Parser

COMMANDS = (simulate, plot, demo_command, record, play, validate, sweep, view, urdf, precompile, fmu)
"""The subcommands' modules, in the order --help lists them."""


def _parser() -> argparse.ArgumentParser:
    parser = Parser(prog=PROG, description='A rotary crane and its load swinging under wind (ROS 2 Jazzy).')
    parser.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line (sys.argv if argv is None: the process's own, which dies with its parent).

    SIGINT, SIGTERM and SIGHUP stop a command alike: its children are stopped and its files closed.
    """
    args = _parser().parse_args(argv)
    if argv is None:
        process.follow_parent()
    try:
        with process.stops_as_interrupt():
            return int(args.func(args))
    except CraneSimError as exc:
        print(f'{PROG}: error: {one_line(exc)}', file=sys.stderr)
        return 2
    except OSError as exc:  # a path that cannot be made or written (under a file, no permission, disk full)
        where = f'{exc.filename}: ' if exc.filename else ''
        print(f'{PROG}: error: {where}{exc.strerror or one_line(exc)}', file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        # Interrupted while stopping after an error: say the error too, or it is lost.
        cause = exc.__context__
        after = f' (while stopping after: {one_line(cause)})' if isinstance(cause, Exception) else ''
        print(f'{PROG}: interrupted{after}', file=sys.stderr)
        return 130


if __name__ == '__main__':
    raise SystemExit(main())
