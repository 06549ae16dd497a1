"""crane-wind-sim plot: the load path and time series of a bag as PNGs, and its animation."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import CliError
from .options import PROG, numeric


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the plot subcommand."""
    p = sub.add_parser('plot', help='draw the load path and time series of a bag as PNGs')
    p.add_argument('bag', type=Path, help='a bag written by simulate or recorded from the node')
    p.add_argument('--out', type=Path, default=None, help='directory of the PNGs (default: beside the bag)')
    p.add_argument('--animate', type=Path, default=None, metavar='FILE',
                   help='also animate the crane, rope, load and wind to FILE.gif (matplotlib and Pillow) '
                      'or FILE.mp4 (needs ffmpeg)')
    p.add_argument('--speed', type=numeric('--speed', low=0.0, high=1.0e4, low_open=True, smallest=1e-3),
                   default=1.0, metavar='X',
                   help='sim seconds per second of animation (default 1: real time)')
    p.add_argument('--fps', type=numeric('--fps', low=0.0, high=1.0e4, low_open=True, smallest=1e-3), default=10.0,
                   help='frames per second of animation (default 10)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run plot with parsed arguments."""
    draw(args.bag, args.out, animate=args.animate, speed=args.speed, fps=args.fps)
    return 0


def draw(bag: Path, out: Path | None, *, animate: Path | None = None, speed: float = 1.0,
         fps: float = 10.0) -> list[Path]:
    """Draw the PNGs of a bag into out (default: beside it), and its animation to animate; return the files."""
    from ..visualisation.plot import plot_bag

    animation = animate
    if animation is not None:  # before drawing anything: a bad suffix or no ffmpeg ends it at once
        from ..visualisation.animate import AnimationError, check_output

        try:
            check_output(animation, speed=speed, fps=fps)
        except AnimationError as exc:
            raise CliError(str(exc)) from None
    files = plot_bag(bag, out or bag.parent / f'{bag.name}_plots')
    if animation is not None:
        from ..visualisation.animate import animate_bag

        def note(text: str) -> None:
            print(f'{PROG}: {text}', file=sys.stderr)

        files.append(animate_bag(bag, animation, speed=speed, fps=fps, on_note=note).path)
    for f in files:
        print(f)
    return files
