"""Builders shared by the bag tests."""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from crane_wind_sim.bag import BagWriter, bag_info, jazzy_typestore, read_raw
from crane_wind_sim.bag.qos import dump_qos
from crane_wind_sim.messages.interface import TYPESTORE
from crane_wind_sim.stamps import stamp

if TYPE_CHECKING:
    from pathlib import Path

    from crane_wind_sim.bag import Storage

TOPICS = {
    '/wind/speed': 'std_msgs/msg/Float64',
    '/wind/velocity': 'geometry_msgs/msg/Vector3Stamped',
    '/load/pose': 'geometry_msgs/msg/PoseStamped',
    '/crane/joint_states': 'sensor_msgs/msg/JointState',
}


def msg(msgtype: str, **fields: Any) -> Any:
    """Build a Jazzy typestore message."""
    return jazzy_typestore().types[msgtype](**fields)


def header(time_ns: int, frame_id: str = 'world') -> Any:
    """Build a std_msgs/Header stamped at time_ns."""
    return msg('std_msgs/msg/Header', stamp=stamp(time_ns, jazzy_typestore().types['builtin_interfaces/msg/Time']),
               frame_id=frame_id)


def sample(topic: str, time_ns: int) -> Any:
    """Build a message of the topic's type whose values depend on time_ns."""
    value = time_ns * 1e-9
    if topic == '/wind/speed':
        return msg('std_msgs/msg/Float64', data=value)
    if topic == '/wind/velocity':
        vector = msg('geometry_msgs/msg/Vector3', x=value, y=-value, z=0.5)
        return msg('geometry_msgs/msg/Vector3Stamped', header=header(time_ns), vector=vector)
    if topic == '/load/pose':
        position = msg('geometry_msgs/msg/Point', x=1.0, y=value, z=-2.0)
        orientation = msg('geometry_msgs/msg/Quaternion', x=0.0, y=0.0, z=0.6, w=0.8)
        pose = msg('geometry_msgs/msg/Pose', position=position, orientation=orientation)
        return msg('geometry_msgs/msg/PoseStamped', header=header(time_ns), pose=pose)
    return msg(
        'sensor_msgs/msg/JointState',
        header=header(time_ns, ''),
        name=['slew', 'luff', 'hoist'],
        position=np.array([value, 0.2, 3.0]),
        velocity=np.array([0.1, 0.0, -value]),
        effort=np.array([], dtype=np.float64),
    )


def sample_records(count: int = 5, step_ns: int = 100_000_000) -> list[tuple[str, int, Any]]:
    """Build (topic, time_ns, msg) records for every topic of TOPICS, in time order."""
    return [
        (topic, i * step_ns, sample(topic, i * step_ns)) for i in range(count) for topic in TOPICS
    ]


def write_bag(
    path: Path,
    records: list[tuple[str, int, Any]] | None = None,
    *,
    storage: Storage = 'mcap',
    **options: Any,
) -> list[tuple[str, int, Any]]:
    """Write records (default sample_records()) on the TOPICS topics; return the records."""
    records = sample_records() if records is None else records
    with BagWriter(path, storage=storage, **options) as writer:
        for topic, msgtype in TOPICS.items():
            writer.add_topic(topic, msgtype)
        for topic, time_ns, message in records:
            writer.write(topic, time_ns, message)
    return records


def assert_msg_equal(actual: Any, expected: Any) -> None:
    """Assert two rosbags messages are equal field by field (arrays compared exactly)."""
    assert type(actual).__name__ == type(expected).__name__
    if dataclasses.is_dataclass(expected):
        for field in dataclasses.fields(expected):
            assert_msg_equal(getattr(actual, field.name), getattr(expected, field.name))
    elif isinstance(expected, np.ndarray):
        assert actual.dtype == expected.dtype
        np.testing.assert_array_equal(actual, expected)
    elif isinstance(expected, list):
        assert len(actual) == len(expected)
        for item_actual, item_expected in zip(actual, expected, strict=True):
            assert_msg_equal(item_actual, item_expected)
    else:
        assert actual == expected


# Bags copied with changes, and a recorder's flush snapshot ------------------------------------


def snapshot_count(bag: Path) -> int:
    """Return the message count of a bag's metadata.yaml (a recorder's flush snapshot), or -1."""
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())
        return int(info['rosbag2_bagfile_information']['message_count'])
    except (OSError, TypeError, KeyError, yaml.YAMLError):
        return -1


def copy_bag(src: Path, dst: Path, *, times: Any, custom: dict[str, str] | None = None,
             topics: set[str] | None = None, extra: list[tuple[str, str, list[tuple[int, Any]]]] = ()) -> Path:
    """Copy a bag with new log times (times(topic, log_ns, data) -> ns or None to drop)."""
    info = bag_info(src)
    kept = [t for t in info.topics if t.count and (topics is None or t.topic in topics)]
    records = []
    for m in read_raw(src, topics={t.topic: t.msgtype for t in kept}):
        t = times(m.topic, m.time_ns, m.data)
        if t is not None:
            records.append((t, m.topic, m.data))
    records.sort(key=lambda r: r[0])
    with BagWriter(dst, custom_data=info.custom_data if custom is None else custom) as writer:
        for t in kept:
            writer.add_topic(t.topic, t.msgtype, qos=dump_qos(t.qos))
        for topic, msgtype, _ in extra:
            writer.add_topic(topic, msgtype)
        for t, topic, data in records:
            writer.write_raw(topic, t, data)
        for topic, _, messages in extra:
            for t, message in messages:
                writer.write(topic, t, message)
    return dst


def altered_poses(src: Path, dst: Path, change: Any) -> Path:
    """Copy a bag with every load/pose changed by change(pose message) (in place)."""
    def times(_topic: str, t: int, _data: bytes) -> int:
        return t

    copy_bag(src, dst, times=times)
    rewritten = dst.parent / f'{dst.name}_altered'
    info = bag_info(dst)
    with BagWriter(rewritten, custom_data=info.custom_data) as writer:
        for t in info.topics:
            writer.add_topic(t.topic, t.msgtype, qos=dump_qos(t.qos))
        for m in read_raw(dst, topics={t.topic: t.msgtype for t in info.topics}):
            data = m.data
            if m.topic == '/load/pose':
                msg = TYPESTORE.deserialize_cdr(data, m.msgtype)
                change(msg)
                data = TYPESTORE.serialize_cdr(msg, m.msgtype)
            writer.write_raw(m.topic, m.time_ns, bytes(data))
    return rewritten


def shift(dx: float) -> Any:
    """Return a change that moves a pose by dx along world x, m."""
    def change(msg: Any) -> None:
        msg.pose.position.x += dx
    return change


def twist(deg: float) -> Any:
    """Return a change that turns a pose's orientation by deg about world z."""
    h = math.radians(deg) / 2.0
    qz = (math.cos(h), 0.0, 0.0, math.sin(h))  # w, x, y, z

    def change(msg: Any) -> None:
        o = msg.pose.orientation
        w, x, y, z = qz
        o.w, o.x, o.y, o.z = (w * o.w - z * o.z, w * o.x - z * o.y, w * o.y + z * o.x, w * o.z + z * o.w)
    return change
