"""Offered QoS profiles in the YAML form that rosbag2 stores for metadata version 9."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import yaml
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2.metadata import dump_qos_v9

from ..errors import BagError, one_line

if TYPE_CHECKING:
    from collections.abc import Sequence
    from enum import Enum

#: rmw's infinite duration, as rosbag2 writes it for deadline, lifespan and lease duration.
INFINITE_SEC = 9223372036
INFINITE_NSEC = 854775807

_POLICIES: dict[str, type[Enum]] = {
    'history': QosHistory,
    'reliability': QosReliability,
    'durability': QosDurability,
    'liveliness': QosLiveliness,
}
_KEYS = (
    'history',
    'depth',
    'reliability',
    'durability',
    'deadline',
    'lifespan',
    'liveliness',
    'liveliness_lease_duration',
    'avoid_ros_namespace_conventions',
)


def qos_profile(
    *,
    reliability: str = 'reliable',
    durability: str = 'volatile',
    history: str = 'keep_last',
    depth: int = 10,
) -> str:
    """Build a one-profile offered QoS YAML with infinite deadline, lifespan and lease.

    Args:
        reliability: ``reliable``, ``best_effort`` or ``system_default``.
        durability: ``volatile``, ``transient_local`` or ``system_default``.
        history: ``keep_last``, ``keep_all``, ``system_default`` or ``unknown`` (what graph
            discovery reports for another process's publisher: DDS does not announce history
            and depth, so ``ros2 bag record`` stores ``unknown`` with depth 0).
        depth: History depth (messages).

    Returns:
        YAML text, a list with one profile, as rosbag2 writes ``offered_qos_profiles``.

    Raises:
        BagError: A policy value is unknown or the depth is negative.

    """
    infinite = {'sec': INFINITE_SEC, 'nsec': INFINITE_NSEC}
    profile = {
        'history': history,
        'depth': depth,
        'reliability': reliability,
        'durability': durability,
        'deadline': dict(infinite),
        'lifespan': dict(infinite),
        'liveliness': 'automatic',
        'liveliness_lease_duration': dict(infinite),
        'avoid_ros_namespace_conventions': False,
    }
    text = yaml.safe_dump([profile], sort_keys=False)
    parse_qos(text)
    return text


#: Policies whose value may be ``unknown``: discovery does not carry a publisher's history.
_UNKNOWN_ALLOWED = frozenset({'history'})


def dump_qos(profiles: Sequence[Qos]) -> str:
    """Return rosbags profiles as the offered QoS YAML of metadata version 9 (see :func:`qos_profile`)."""
    return yaml.safe_dump(dump_qos_v9(list(profiles)), sort_keys=False)


def _policy(key: str, value: object, index: int) -> Enum:
    """Map a policy name (or rosbag2 v8 integer) onto its rosbags enum member."""
    enum = _POLICIES[key]
    allowed = [x for x in enum.__members__ if x != 'UNKNOWN' or key in _UNKNOWN_ALLOWED]
    try:
        if isinstance(value, int) and not isinstance(value, bool):
            return enum(value)
        if isinstance(value, str):
            member = enum.__members__[value.upper()]
            if member.name in allowed:
                return member
    except (KeyError, ValueError):
        pass
    names = sorted(x.lower() for x in allowed)
    msg = f'QoS profile {index}: {key} {value!r} is not one of {names}'
    raise BagError(msg)


def _duration(key: str, value: object, index: int) -> QosTime:
    """Check a ``{sec, nsec}`` mapping and convert it."""
    if isinstance(value, dict) and set(value) == {'sec', 'nsec'}:
        sec, nsec = value['sec'], value['nsec']
        if all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in (sec, nsec)):
            return QosTime(sec, nsec)
    msg = f'QoS profile {index}: {key} {value!r} is not a mapping of non-negative sec and nsec'
    raise BagError(msg)


def parse_qos(text: str) -> list[Qos]:
    """Parse offered QoS profiles YAML into rosbags profiles.

    Args:
        text: YAML list of profiles with the keys rosbag2 writes (history, depth, reliability,
            durability, deadline, lifespan, liveliness, liveliness_lease_duration,
            avoid_ros_namespace_conventions).

    Returns:
        The profiles, in order.

    Raises:
        BagError: The text is not YAML, not a list of profiles, or a profile is invalid.

    """
    try:
        items = yaml.safe_load(text)
    except yaml.YAMLError as err:
        problem = one_line(err)
        msg = f'QoS profiles are not valid YAML: {problem}'
        raise BagError(msg) from None
    if not isinstance(items, list) or not items:
        msg = f'QoS profiles must be a non-empty YAML list, got {type(items).__name__}'
        raise BagError(msg)

    profiles: list[Qos] = []
    for index, item in enumerate(items):
        if not isinstance(item, dict) or set(item) != set(_KEYS):
            have = sorted(item) if isinstance(item, dict) else type(item).__name__
            msg = f'QoS profile {index}: expected keys {sorted(_KEYS)}, got {have}'
            raise BagError(msg)
        depth = item['depth']
        if not isinstance(depth, int) or isinstance(depth, bool) or depth < 0:
            msg = f'QoS profile {index}: depth {depth!r} is not a non-negative integer'
            raise BagError(msg)
        avoid = item['avoid_ros_namespace_conventions']
        if not isinstance(avoid, bool):
            msg = f'QoS profile {index}: avoid_ros_namespace_conventions {avoid!r} is not a bool'
            raise BagError(msg)
        profiles.append(
            Qos(
                history=cast('QosHistory', _policy('history', item['history'], index)),
                depth=depth,
                reliability=cast(
                    'QosReliability', _policy('reliability', item['reliability'], index)
                ),
                durability=cast('QosDurability', _policy('durability', item['durability'], index)),
                deadline=_duration('deadline', item['deadline'], index),
                lifespan=_duration('lifespan', item['lifespan'], index),
                liveliness=cast('QosLiveliness', _policy('liveliness', item['liveliness'], index)),
                liveliness_lease_duration=_duration(
                    'liveliness_lease_duration', item['liveliness_lease_duration'], index
                ),
                avoid_ros_namespace_conventions=avoid,
            ),
        )
    return profiles


#: The profile rclpy publishers offer by default: reliable, volatile, keep_last 10.
DEFAULT_QOS = qos_profile()
