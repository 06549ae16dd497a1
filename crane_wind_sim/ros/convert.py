"""Conversions between the node's plain records and rclpy messages."""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from .. import stamps
from .diagnostics import Status


def message_class(msgtype: str) -> Any:
    """Return rclpy's message class of a type name such as 'geometry_msgs/msg/PoseStamped'."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def stamp(time_ns: int) -> Time:
    """Return a builtin_interfaces/Time of nanoseconds."""
    return stamps.stamp(time_ns, Time)


def clock(time_ns: int) -> Clock:
    """Return the /clock message of a sim time, ns."""
    return Clock(clock=stamp(time_ns))


def diagnostic_array(statuses: Sequence[Status], *, time_ns: int, hardware_id: str) -> DiagnosticArray:
    """Return the DiagnosticArray of statuses, stamped with the sim time."""
    return DiagnosticArray(
        header=Header(stamp=stamp(time_ns)),
        status=[
            DiagnosticStatus(
                level=bytes([int(s.level)]),
                name=s.name,
                message=s.message,
                hardware_id=hardware_id,
                values=[KeyValue(key=k, value=v) for k, v in s.values],
            )
            for s in statuses
        ],
    )
