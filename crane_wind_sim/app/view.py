"""crane-wind-sim view: the live node served to Foxglove over WebSocket."""

from __future__ import annotations

import argparse

from .. import config
from ..errors import CliError
from .options import numeric, ros_errors


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the view subcommand."""
    from ..visualisation.view import DEFAULT_PORT

    p = sub.add_parser(
        'view', help='serve the live node to Foxglove over WebSocket (no ROS install or bridge needed)',
        description="Subscribe to the simulator node's topics over DDS (raw CDR) and serve them as they are "
        '(ROS 2 schemas, CDR) on a Foxglove WebSocket server on 127.0.0.1 (loopback only), with foxglove-sdk: '
        'in the Foxglove app, Open connection, ws://localhost:PORT, then import foxglove/crane_wind_sim.json. '
        "Default topics: the node's inputs and outputs, /clock, /diagnostics, its markers, /tf, /tf_static. "
        'Ctrl-C or SIGTERM stops it.',
    )
    p.add_argument('topics', nargs='*', metavar='TOPIC', help='absolute topic names (default: as above)')
    p.add_argument('-a', '--all', action='store_true', dest='all_topics',
                   help='serve every published topic (but /rosout and /parameter_events)')
    p.add_argument('--port', type=numeric('--port', low=0, high=65535, integer=True), default=DEFAULT_PORT,
                   help=f'TCP port on 127.0.0.1 (default: {DEFAULT_PORT}; 0 takes a free one, printed)')
    p.add_argument('--namespace', default='/', help="the simulator node's namespace (default: /)")
    p.add_argument('--node', default=config.NODE_NAME,
                   help=f"the simulator node's name, for its ~/ topics (default: {config.NODE_NAME})")
    p.add_argument('--duration',
                   type=numeric('--duration', low=0.0, high=1.0e7, low_open=True, smallest=1e-3, unit=' s'),
                   default=None, metavar='S', help='stop after S seconds (wall time)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Serve the live topics to Foxglove until Ctrl-C, SIGTERM or --duration."""
    if args.all_topics and args.topics:
        msg = 'give topics or --all, not both'
        raise CliError(msg)
    with ros_errors():
        from ..visualisation.view import ViewError, ViewOptions
        from ..visualisation.view import view as serve

        try:
            serve(ViewOptions(
                port=args.port, topics=tuple(args.topics), all_topics=args.all_topics,
                namespace=args.namespace, node=args.node, duration_s=args.duration,
            ))
        except ViewError as exc:
            raise CliError(str(exc)) from None
    return 0
