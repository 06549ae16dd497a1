"""The ROS 2 Jazzy message types (rosbags' typestore) that messages and bags are built and read with."""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING

from rosbags.typesys import Stores, get_typestore

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore


@cache
def jazzy_typestore() -> Typestore:
    """Return the shared rosbags typestore of ROS 2 Jazzy message types.

    Returns:
        The typestore; build messages with ``jazzy_typestore().types['std_msgs/msg/Float64']``.

    """
    return get_typestore(Stores.ROS2_JAZZY)
