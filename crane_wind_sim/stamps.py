"""Sim time as integer nanoseconds, and its one set of conversions: ROS stamps and seconds.

The package keeps every time as an int of nanoseconds. A ROS stamp (builtin_interfaces/msg/Time or
Duration, the clock of rosgraph_msgs/msg/Clock) is that int's ``sec`` and ``nanosec``; seconds are a
float. The arithmetic is integer: ``sec * NS_PER_S + nanosec`` one way, ``divmod(ns, NS_PER_S)`` the
other, so that a time goes to a stamp and back unchanged.

This module imports nothing of the package, so every layer (the core included) can use it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, TypeVar

NS_PER_S = 1_000_000_000
"""Nanoseconds in a second."""

T = TypeVar('T')


class Stamp(Protocol):
    """What a ROS stamp has: whole seconds and the nanoseconds past them (Time, Duration, a clock)."""

    @property
    def sec(self) -> int:
        """Whole seconds."""
        ...

    @property
    def nanosec(self) -> int:
        """Nanoseconds past sec, in [0, NS_PER_S)."""
        ...


def stamp_ns(stamp: Stamp) -> int:
    """Return the nanoseconds of a stamp: ``int(sec) * NS_PER_S + int(nanosec)``.

    Args:
        stamp: a builtin_interfaces Time or Duration (rclpy's or rosbags'), or anything with sec and
            nanosec.

    Returns:
        The time in integer nanoseconds (a Python int, whatever integer type the fields are).

    """
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def split(time_ns: int) -> tuple[int, int]:
    """Return (sec, nanosec) of time_ns: ``divmod(time_ns, NS_PER_S)``, nanosec in [0, NS_PER_S)."""
    return divmod(time_ns, NS_PER_S)


def stamp(time_ns: int, make: Callable[..., T]) -> T:
    """Return ``make(sec=..., nanosec=...)`` of time_ns (split()).

    Args:
        time_ns: the time in nanoseconds.
        make: the stamp's type, e.g. ``jazzy_typestore().types['builtin_interfaces/msg/Time']`` or
            rclpy's ``builtin_interfaces.msg.Time``.

    Returns:
        The stamp.

    """
    sec, nanosec = divmod(time_ns, NS_PER_S)
    return make(sec=sec, nanosec=nanosec)


def from_seconds(seconds: float) -> int:
    """Return seconds in nanoseconds, rounded to the nearest: ``round(seconds * NS_PER_S)``."""
    return round(seconds * NS_PER_S)


def to_seconds(time_ns: int) -> float:
    """Return time_ns in seconds: ``time_ns / NS_PER_S`` (true division)."""
    return time_ns / NS_PER_S


__all__ = ['NS_PER_S', 'Stamp', 'from_seconds', 'split', 'stamp', 'stamp_ns', 'to_seconds']
