"""crane-wind-sim play: a bag's topics published with their recorded timing and QoS."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import numeric, ros_errors


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the play subcommand."""
    from ..bag.play import DEFAULT_CLOCK_HZ, NODE_NAME

    p = sub.add_parser(
        'play', help="publish a bag's topics with their recorded timing and QoS",
        description="Publish a bag's messages (raw CDR) with their recorded timing and QoS, as ros2 bag "
        'play does. The whole bag is checked before the first message goes out. With --start-paused '
        f'it waits for a call of /{NODE_NAME}/resume (std_srvs/Trigger; also ~/pause, ~/toggle_paused), '
        'or Enter when stdin is a terminal.',
    )
    p.add_argument('bag', type=Path, help='the bag (directory, or a .mcap or .db3 file)')
    p.add_argument('-r', '--rate', type=numeric('--rate', low=0.0, high=1.0e6, low_open=True, smallest=1e-3),
                   default=1.0,
                   help='playback speed factor (default: 1)')
    p.add_argument('-l', '--loop', action='store_true', help='play again and again until stopped')
    p.add_argument('--topics', nargs='+', default=[], metavar='TOPIC', help='play only these topics')
    p.add_argument('-m', '--remap', nargs='+', action='extend', default=[], metavar='FROM:=TO',
                   help='publish topic FROM of the bag as TO')
    p.add_argument('--clock', nargs='?',
                   type=numeric('--clock', low=0.0, high=1.0e4, low_open=True, smallest=1e-3, unit=' Hz'),
                   const=DEFAULT_CLOCK_HZ, default=None, metavar='HZ',
                   help=f'publish /clock with the bag time at HZ (default {DEFAULT_CLOCK_HZ:g} Hz)')
    p.add_argument('--start-paused', action='store_true', help='start paused; resume with ~/resume')
    p.add_argument('--start-offset', type=numeric('--start-offset', low=0.0, high=1.0e9, unit=' s'), default=0.0,
                   metavar='S', help="skip the bag's first S seconds")
    p.add_argument('--playback-duration', type=numeric('--playback-duration', low=0.0, high=1.0e9, low_open=True,
                                                       smallest=1e-3, unit=' s'),
                   default=None, metavar='S', help='play at most S seconds of the bag')
    p.add_argument('-d', '--delay', type=numeric('--delay', low=0.0, high=1.0e6, unit=' s'), default=0.0, metavar='S',
                   help='wait S seconds after creating the publishers, before playing')
    p.add_argument('--node-name', default=NODE_NAME, help=f"the player node's name (default: {NODE_NAME})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Play a bag until its end (or, with --loop, until Ctrl-C or SIGTERM)."""
    with ros_errors():
        from ..bag.play import PlayOptions, parse_remap
        from ..bag.play import play as run_player

        run_player(PlayOptions(
            bag=args.bag, rate=args.rate, loop=args.loop, topics=tuple(args.topics),
            remap=tuple(parse_remap(x) for x in args.remap), clock_hz=args.clock,
            start_paused=args.start_paused, start_offset_s=args.start_offset,
            playback_duration_s=args.playback_duration, delay_s=args.delay, node_name=args.node_name,
        ))
    return 0
