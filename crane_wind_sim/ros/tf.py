"""The node's TF broadcaster: /tf each tick (or at tf_rate_hz of sim time) and /tf_static once.

tf2_msgs is part of every ROS install but not of the PyPI wheels; without it the node publishes
no TF and says so once at start (dev/build_msgs builds the package from wheels). The frames
and their transforms are frames.py's; the bytes are packed by cdr.TfEncoder.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..messages import frames, markers
from ..messages.cdr import TF_HOOK_ROW_COLUMNS, TF_ROW_COLUMNS, TfEncoder

TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
"""tf2_ros's for /tf (DynamicBroadcasterQoS)."""
TF_STATIC_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
)
"""tf2_ros's for /tf_static (StaticBroadcasterQoS): late joiners get the static frames."""
MISSING = 'tf2_msgs is not installed: no /tf or /tf_static (see docs/visualisation.md)'


def tf_message_class() -> Any:
    """Return rclpy's tf2_msgs/msg/TFMessage class, None if tf2_msgs does not import."""
    try:
        return importlib.import_module('tf2_msgs.msg').TFMessage
    except ImportError:
        return None


class TfBroadcaster:
    """Publishes the frames of frames.py for a node; publish() at each tick."""

    def __init__(self, node: Node, values: Mapping[str, Any], hook_offset: Sequence[float], msg_class: Any) -> None:
        """Create the publishers; the static frames go out at the first publish()."""
        self._frames = frames.Frames.from_values(values)
        tip = bool(values['publish_boom_tip_tf'])
        hook = frames.hooked(values)  # boom tip -> hook block -> load
        self._encoder = TfEncoder(self._frames.dynamic(boom_tip=tip, hook=hook))
        columns = TF_HOOK_ROW_COLUMNS if hook else TF_ROW_COLUMNS
        self._columns = columns if tip else columns[2:]
        self._static_encoder = TfEncoder(self._frames.static())
        self._static = frames.static_transforms(hook_offset)
        rate = values['tf_rate_hz']
        self._period = None if rate == 0.0 else markers.period_ns(rate)
        self._last: int | None = None
        self._static_sent = False
        self._publisher = node.create_publisher(msg_class, frames.TF_TOPIC, TF_QOS)
        self._static_publisher = node.create_publisher(msg_class, frames.TF_STATIC_TOPIC, TF_STATIC_QOS)
        self._listened = False

    @property
    def listened(self) -> bool:
        """Return whether /tf had subscribers at the last listen()."""
        return self._listened

    def listen(self) -> None:
        """Look up whether /tf has subscribers (the node does it every so often, not every tick)."""
        self._listened = self._publisher.get_subscription_count() > 0

    def row_layout(self) -> tuple[Any, tuple[tuple[int, ...], ...]]:
        """Return /tf's layout and row columns, for the node's cdr.RowPacker."""
        return self._encoder.row_layout(self._columns)

    def publish(self, time_ns: int, message: bytearray | None) -> None:
        """Publish /tf for the tick at time_ns if due, /tf_static the first time.

        message: /tf's bytes for the tick (packed with row_layout()); None: nobody listens.
        """
        if not self._static_sent:
            self._static_publisher.publish(self._static_encoder.encode(time_ns, self._static))
            self._static_sent = True
        if self._period is not None:  # kept while nobody listens: the rate's phase does not move
            if not markers.due(time_ns, self._last, self._period):
                return
            self._last = time_ns
        if message is not None:
            self._publisher.handle.publish_raw(message)  # the handle takes a bytearray (Publisher.publish: bytes)

    def reset(self) -> None:
        """Start the rate's periods again (after ~/reset, at t = 0)."""
        self._last = None


def broadcaster(node: Node, values: Mapping[str, Any], hook_offset: Sequence[float]) -> TfBroadcaster | None:
    """Return the node's TF broadcaster; None if publish_tf is off or tf2_msgs is missing (logged once).

    Raises:
        ParameterError: A frame id is invalid (frames.Frames.from_values).
    """
    if not values['publish_tf']:
        return None
    frames.Frames.from_values(values)  # bad frame ids are an error with or without tf2_msgs
    cls = tf_message_class()
    if cls is None:
        node.get_logger().info(MISSING)
        return None
    return TfBroadcaster(node, values, hook_offset, cls)
