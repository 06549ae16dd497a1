"""The node's wind inputs: anemometers, their messages as wind vectors, and how they are fused.

Sources. Source 0 is the interface's wind input: `wind/speed` and `wind/velocity` together (the
last message of either is the reading, as in the offline simulator), read by the core's own
anemometer (`wind.anemometer_mount`: on the boom tip, or fixed at `wind.anemometer_height`).
Further anemometers come from the parameters `anemometers.topics`, `anemometers.types` ('speed'
or 'velocity') and `anemometers.heights`.

Fusion policy (only when further anemometers are configured): core.wind.fuse. Every reading is
brought through the power-law profile (`wind.profile: power_law`; with `none` readings are taken
as they are) to the height of the core's anemometer (the boom tip's, or `wind.anemometer_height`);
of the fresh sources (no older than `wind.timeout` in sim time) the one with the highest 3-second
gust is taken, as crane practice takes the worst gust; if no source is fresh, the most recent
reading. The fusion is redone whenever a reading arrives and handed to Simulation.set_wind, so the
core's wind age is that of the newest reading of any source, and the core's stale policy
(`wind.stale_policy`) applies when all sources fall silent.

Without further anemometers the node hands wind messages to interface.apply_input, as the offline
simulator does, so that lockstep runs match it exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

from .. import stamps
from ..core import InputError, ParameterError
from ..core.inputs import ABSURD_WIND
from ..core.wind import AnemometerReading, FusedWind, GustMeter, fuse, profile_scale
from ..core.wind import wind_vector as core_wind_vector
from ..messages.interface import INPUTS

Vec3 = tuple[float, float, float]

WIND_TYPES: dict[str, str] = {
    'speed': INPUTS['wind_speed'].msgtype,
    'velocity': INPUTS['wind_velocity'].msgtype,
}
"""Anemometer type -> message type."""

DEFAULT_TOPICS = (INPUTS['wind_speed'].name, INPUTS['wind_velocity'].name)


class Anemometer(NamedTuple):
    """A further anemometer."""

    topic: str
    """Topic name, relative to the node's namespace unless absolute."""
    kind: str
    """'speed' or 'velocity' (see WIND_TYPES)."""
    height: float
    """Mounting height, m."""


def parse_anemometers(
    topics: Sequence[str], types: Sequence[str], heights: Sequence[float]
) -> tuple[Anemometer, ...]:
    """Return the anemometers that the three parallel parameter lists describe.

    Raises:
        ParameterError: The lists differ in length, a type is unknown, a height is not positive,
            or a topic is empty, repeated or one of the default wind topics.
    """
    if not len(topics) == len(types) == len(heights):
        msg = (
            f'anemometers.topics, anemometers.types and anemometers.heights must have the same '
            f'length, got {len(topics)}, {len(types)} and {len(heights)}'
        )
        raise ParameterError(msg)
    seen: set[str] = set()
    out = []
    for i, (topic, kind, height) in enumerate(zip(topics, types, heights)):
        name = topic.strip()
        if not name:
            msg = f'anemometers.topics[{i}] is empty'
            raise ParameterError(msg)
        if name in seen or name.lstrip('/') in DEFAULT_TOPICS:
            msg = f'anemometers.topics[{i}] = {topic!r} is already a wind input'
            raise ParameterError(msg)
        seen.add(name)
        if kind not in WIND_TYPES:
            msg = f'anemometers.types[{i}] must be one of {", ".join(WIND_TYPES)}, got {kind!r}'
            raise ParameterError(msg)
        height = float(height)
        if not math.isfinite(height) or height <= 0.0:
            msg = f'anemometers.heights[{i}] must be positive, got {height!r} m'
            raise ParameterError(msg)
        out.append(Anemometer(name, kind, height))
    return tuple(out)


def check_wind(vector: Vec3) -> Vec3:
    """Return vector if the core would accept it as a wind, m/s.

    Raises:
        InputError: A component is not finite or the speed is absurd (as Simulation.set_wind).
    """
    for v in vector:
        if not math.isfinite(v):
            msg = f'wind velocity is not finite: {list(vector)!r}'
            raise InputError(msg)
    speed = math.hypot(*vector)
    if speed > ABSURD_WIND:
        msg = f'wind speed {speed:.6g} m/s is absurd (limit {ABSURD_WIND:g} m/s)'
        raise InputError(msg)
    return vector


def wind_vector(kind: str, msg: Any, *, direction: float, frame_id: str) -> Vec3:
    """Return the wind vector (world frame, m/s) that a wind message reads, checked as the core does.

    Args:
        kind: 'speed' (std_msgs/Float64) or 'velocity' (geometry_msgs/Vector3Stamped).
        msg: The message (rosbags object).
        direction: Where a speed's air goes, rad, ENU (parameter wind.direction).
        frame_id: The world frame; a vector in another frame is refused.

    Raises:
        InputError: Not finite, a negative or absurd speed, or a vector in another frame.
    """
    if kind == 'speed':
        speed = float(msg.data)
        if not math.isfinite(speed):
            text = f'wind speed is not finite: {speed!r}'
            raise InputError(text)
        if speed < 0.0:
            text = f'wind speed must not be negative, got {speed!r} m/s'
            raise InputError(text)
        return check_wind(core_wind_vector(speed, direction))
    frame = msg.header.frame_id
    if frame not in ('', frame_id):
        text = f'wind velocity in frame {frame!r}; expected {frame_id!r}'
        raise InputError(text)
    v = msg.vector
    return check_wind((float(v.x), float(v.y), float(v.z)))


def horizontal_speed(vector: Vec3) -> float:
    """Return the horizontal speed of a wind vector, m/s."""
    return math.hypot(vector[0], vector[1])


class WindInputs:
    """The latest reading of each wind source, its 3-second gust, and their fusion."""

    def __init__(self, heights: Sequence[float | None]) -> None:
        """Track one source per height, m (None: the core's own anemometer, at the reference height)."""
        self._heights = tuple(heights)
        self._latest: list[tuple[Vec3, int] | None] = [None] * len(self._heights)
        self._gusts = [GustMeter() for _ in self._heights]

    def __len__(self) -> int:
        """Return the number of sources."""
        return len(self._heights)

    def reset(self) -> None:
        """Forget every reading."""
        self._latest = [None] * len(self._heights)
        for g in self._gusts:
            g.reset()

    def height(self, source: int) -> float | None:
        """Return a source's mounting height, m (None: the core's own anemometer)."""
        return self._heights[source]

    def update(self, source: int, vector: Vec3, time_ns: int) -> None:
        """Hold a source's new reading (world frame, m/s, at its anemometer), taken at sim time time_ns."""
        self._latest[source] = (vector, time_ns)
        self._gusts[source].add(time_ns, horizontal_speed(vector))

    def vector(self, source: int) -> Vec3 | None:
        """Return a source's latest reading, None if it has sent none."""
        latest = self._latest[source]
        return None if latest is None else latest[0]

    def gust(self, source: int, now_ns: int) -> float | None:
        """Return a source's 3-second gust at now_ns, m/s (None before any reading)."""
        return self._gusts[source].value(now_ns)

    def age(self, source: int, now_ns: int) -> float | None:
        """Return the age of a source's reading, s, None if it has sent none."""
        latest = self._latest[source]
        return None if latest is None else (now_ns - latest[1]) * 1e-9

    def stale(self, source: int, now_ns: int, timeout: float) -> bool:
        """Return whether a source is stale: silent for longer than timeout s (0: never stale)."""
        if timeout <= 0.0:
            return False
        latest = self._latest[source]
        return latest is None or now_ns - latest[1] > stamps.from_seconds(timeout)

    def fused(
        self, now_ns: int, *, timeout: float, reference_height: float, exponent: float, profile: str
    ) -> FusedWind | None:
        """Return the fusion of core.wind.fuse (see the module doc), None before any reading."""
        readings: list[AnemometerReading | None] = []
        for i, latest in enumerate(self._latest):
            if latest is None:
                readings.append(None)
                continue
            height = self._heights[i]
            gust = self._gusts[i].value(now_ns)
            readings.append(AnemometerReading(
                latest[0], 0.0 if gust is None else gust,
                reference_height if height is None else height, latest[1],
            ))
        return fuse(
            readings, now_ns=now_ns, timeout=timeout, reference_height=reference_height,
            exponent=exponent, profile=profile,
        )


def fuse_with(
    inputs: WindInputs, source: int, vector: Vec3, time_ns: int, *, timeout: float,
    reference_height: float, exponent: float, profile: str,
) -> Vec3:
    """Hold a source's new reading and return the fused wind for the core, m/s.

    Raises:
        InputError: The reading, brought to the reference height, is one the core would refuse
            (absurd); it is then not held.
    """
    height = inputs.height(source)
    if profile == 'power_law' and height is not None:
        k = profile_scale(height, reference_height, exponent)
        check_wind((k * vector[0], k * vector[1], k * vector[2]))
    inputs.update(source, vector, time_ns)
    fused = inputs.fused(
        time_ns, timeout=timeout, reference_height=reference_height, exponent=exponent, profile=profile
    )
    assert fused is not None  # a reading was just held
    return fused.vector
