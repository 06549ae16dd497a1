"""Reading and writing rosbag2 bags; the only package that knows storage formats.

Recording, playing and validating need rclpy or the simulator and live in their own modules
(:mod:`.record`, :mod:`.play`, :mod:`.validate`, :mod:`.recover`); they are not imported here.
"""

from __future__ import annotations

from ..errors import BagError
from ..messages.typestore import jazzy_typestore
from .qos import DEFAULT_QOS, qos_profile
from .reader import (
    BagInfo,
    BagMessage,
    BagPath,
    RawMessage,
    TopicInfo,
    bag_info,
    read_custom_data,
    read_messages,
    read_raw,
)
from .writer import STATE_KEY, BagWriter, Storage

__all__ = [
    'DEFAULT_QOS',
    'STATE_KEY',
    'BagError',
    'BagInfo',
    'BagMessage',
    'BagPath',
    'BagWriter',
    'RawMessage',
    'Storage',
    'TopicInfo',
    'bag_info',
    'jazzy_typestore',
    'qos_profile',
    'read_custom_data',
    'read_messages',
    'read_raw',
]
