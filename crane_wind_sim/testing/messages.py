"""Messages for a test: inputs to publish, stamps, and buffers of what the kit receives."""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import stamps
from ..messages import interface

_T = interface.TYPESTORE.types


def _time(time_ns: int) -> Any:
    return stamps.stamp(time_ns, _T['builtin_interfaces/msg/Time'])


def stamp_ns(msg: Any) -> int:
    """Return the header stamp of a rosbags message, ns."""
    return stamps.stamp_ns(msg.header.stamp)


def joint_command(
    velocity: Mapping[str, float] | None = None,
    position: Mapping[str, float] | None = None,
    *,
    stamp: int = 0,
) -> Any:
    """Return a sensor_msgs/JointState command: velocity and/or position targets by joint name."""
    velocity, position = dict(velocity or {}), dict(position or {})
    names = list(velocity) + [n for n in position if n not in velocity]
    return _T['sensor_msgs/msg/JointState'](
        header=_T['std_msgs/msg/Header'](stamp=_time(stamp), frame_id=''),
        name=names,
        position=np.array([position.get(n, math.nan) for n in names], dtype=np.float64),
        velocity=np.array([velocity.get(n, math.nan) for n in names], dtype=np.float64),
        effort=np.zeros(0, dtype=np.float64),
    )


def wind_speed(speed: float) -> Any:
    """Return a std_msgs/Float64 wind speed, m/s."""
    return _T['std_msgs/msg/Float64'](data=float(speed))


def wind_velocity(x: float, y: float, z: float = 0.0, *, stamp: int = 0, frame_id: str = 'world') -> Any:
    """Return a geometry_msgs/Vector3Stamped wind vector, m/s."""
    return _T['geometry_msgs/msg/Vector3Stamped'](
        header=_T['std_msgs/msg/Header'](stamp=_time(stamp), frame_id=frame_id),
        vector=_T['geometry_msgs/msg/Vector3'](x=float(x), y=float(y), z=float(z)),
    )


def bag_inputs(
    bag: str | Path,
    *,
    topics: Iterable[str] | None = None,
    start_s: float = 0.0,
    duration_s: float | None = None,
    at_s: float = 0.0,
) -> list[tuple[int, str, Any]]:
    """Return a bag's input messages as a feed: (sim time ns, topic, message).

    Args:
        bag: The bag (e.g. ``share_path('bags', 'anemometer_2012_06_07_crane_gusts')``).
        topics: Topics to take (default: the simulator's input topics, root namespace).
        start_s: Skip this much of the bag's start (s of bag time).
        duration_s: Take at most this much bag time (s); None: to its end.
        at_s: The sim time (s) at which the bag's time start_s plays.
    """
    from ..bag import bag_info, read_messages

    info = bag_info(bag)
    wanted = set(topics) if topics is not None else set(interface.input_topics())
    types = {t.topic: t.msgtype for t in info.topics if t.topic in wanted}
    first = info.start_ns + stamps.from_seconds(start_s)
    last = None if duration_s is None else first + stamps.from_seconds(duration_s)
    out = []
    for m in read_messages(bag, topics=types):
        if m.time_ns < first or (last is not None and m.time_ns > last):
            continue
        out.append((m.time_ns - first + stamps.from_seconds(at_s), m.topic, m.msg))
    return out


# Buffers of what the kit receives ------------------------------------------------------------


class Received:
    """The messages received on one topic, deserialized on demand (rosbags objects).

    raw holds each message's CDR bytes and times_ns the monotonic time (time.monotonic_ns()) it
    came, one for one.
    """

    def __init__(self, topic: str, msgtype: str) -> None:
        """Start empty."""
        self.topic = topic
        self.msgtype = msgtype
        self.raw: list[bytes] = []
        self.times_ns: list[int] = []
        self._decoded: list[Any] = []

    def add(self, data: bytes) -> None:
        """Keep a message that has just come (a raw subscription's callback)."""
        self.times_ns.append(time.monotonic_ns())
        self.raw.append(data)

    def __len__(self) -> int:
        """Return how many messages came."""
        return len(self.raw)

    @property
    def messages(self) -> list[Any]:
        """Return every message so far."""
        while len(self._decoded) < len(self.raw):
            self._decoded.append(interface.deserialize(self.raw[len(self._decoded)], self.msgtype))
        return self._decoded

    @property
    def latest(self) -> Any:
        """Return the last message, or None."""
        if not self.raw:
            return None
        if len(self._decoded) == len(self.raw):
            return self._decoded[-1]
        return interface.deserialize(self.raw[-1], self.msgtype)

    @property
    def latest_stamp_ns(self) -> int | None:
        """Return the header stamp of the last message (ns), None without one."""
        msg = self.latest
        return stamp_ns(msg) if msg is not None and hasattr(msg, 'header') else None

    def clear(self) -> None:
        """Forget what came so far."""
        self.raw.clear()
        self.times_ns.clear()
        self._decoded.clear()

    def since(self, time_ns: int) -> list[Any]:
        """Return the messages stamped at or after time_ns."""
        return [m for m in self.messages if stamp_ns(m) >= time_ns]


