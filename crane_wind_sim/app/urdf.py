"""crane-wind-sim urdf: the crane's URDF, as the node publishes it on robot_description."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import config


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the urdf subcommand."""
    from ..messages.urdf import TOPICS

    p = sub.add_parser(
        'urdf', help="print the crane's URDF, as the node publishes it on robot_description",
        description="Print the crane's URDF for parameter files and overrides, as the node with these "
        "parameters publishes it on robot_description: for robot_state_publisher's robot_description "
        "parameter, check_urdf or RViz (docs/ros2-control.md).",
    )
    p.add_argument('--params', action='append', type=Path, default=[], metavar='FILE',
                   help='ROS 2 parameter file (/**/crane_wind_sim: ros__parameters:), repeatable, in order')
    p.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                   help='parameter override, as ros2 run ... -p NAME:=VALUE; repeatable')
    p.add_argument('--joint-commands-topic', default=TOPICS['joint_commands'], metavar='TOPIC',
                   help="the node's joint_commands topic as resolved, for the <ros2_control> block "
                   f"(default: {TOPICS['joint_commands']})")
    p.add_argument('--joint-states-topic', default=TOPICS['joint_states'], metavar='TOPIC',
                   help=f"the node's joint_states topic as resolved (default: {TOPICS['joint_states']})")
    p.add_argument('-o', '--out', type=Path, default=None, metavar='FILE', help='write to FILE instead of stdout')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print (or write) the crane's URDF for the parameters given."""
    from ..messages.urdf import crane_urdf

    values = config.resolve(list(args.params), list(args.param))
    text = crane_urdf(values, {'joint_commands': args.joint_commands_topic, 'joint_states': args.joint_states_topic})
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text)
    return 0
