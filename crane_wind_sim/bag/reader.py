"""Read messages and metadata from rosbag2 bags."""

from __future__ import annotations

import heapq
import os
from contextlib import ExitStack, contextmanager, suppress
from operator import attrgetter
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import yaml
from rosbags.highlevel import AnyReader
from rosbags.interfaces import ConnectionExtRosbag2
from rosbags.rosbag2 import Reader

from ..errors import BagError, one_line
from ..messages.typestore import jazzy_typestore
from .writer import STATE_KEY, STATE_RECORDING, is_being_written

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator, Mapping, Sequence

    from rosbags.interfaces import Connection, Qos

BagPath = str | os.PathLike[str]

_STORAGE_SUFFIXES = ('.db3', '.mcap')


class BagMessage(NamedTuple):
    """One deserialized message of a bag."""

    topic: str
    msgtype: str
    time_ns: int
    msg: Any


class RawMessage(NamedTuple):
    """One message of a bag as its CDR bytes."""

    topic: str
    msgtype: str
    time_ns: int
    data: bytes


class TopicInfo(NamedTuple):
    """A topic of a bag, as its metadata describes it."""

    topic: str
    msgtype: str
    count: int  # type: ignore[assignment]  # a field named as tuple.count
    qos: list[Qos]
    """Offered QoS profiles recorded for it (empty if the bag has none)."""
    digest: str
    """Type description hash (``RIHS01_...``), empty if not recorded."""


class BagInfo(NamedTuple):
    """What a bag holds."""

    path: Path
    topics: list[TopicInfo]
    count: int  # type: ignore[assignment]  # a field named as tuple.count
    start_ns: int
    """Log time of the first message (0 for an empty bag)."""
    end_ns: int
    """Log time of the last message (0 for an empty bag)."""
    custom_data: dict[str, str]


def _problem(err: BaseException) -> str:
    """Describe an exception on one line, naming its type unless it is one of rosbags' own."""
    text = one_line(err)
    if type(err).__module__.startswith('rosbags.') or not str(err).strip():
        return text
    return f'{type(err).__name__}: {text}'


def _check_path(path: Path) -> None:
    """Refuse a path that cannot be a rosbag2 bag before rosbags looks at it."""
    if not path.exists():
        msg = f'{path}: no such bag, the path does not exist'
        raise BagError(msg)
    if path.is_dir():
        if not (path / 'metadata.yaml').is_file():
            what = 'empty directory' if not any(path.iterdir()) else 'directory'
            msg = f'{path}: {what} without metadata.yaml, not a rosbag2 bag'
            raise BagError(msg)
    elif path.suffix not in _STORAGE_SUFFIXES:
        msg = f'{path}: not a rosbag2 bag, expected a bag directory or a .mcap or .db3 file'
        raise BagError(msg)


def _check_complete(path: Path) -> None:
    """Refuse a streamed bag whose recorder has not closed it (still recording, or killed)."""
    if not path.is_dir():
        return
    try:
        info = yaml.safe_load((path / 'metadata.yaml').read_text(encoding='utf-8'))
        state = info['rosbag2_bagfile_information']['custom_data'][STATE_KEY]
    except Exception:  # noqa: BLE001 - anything unreadable is for rosbags to report
        return
    if state != STATE_RECORDING:
        return
    if is_being_written(path):
        msg = f'{path}: still being recorded (a running recorder holds it); stop it first'
    else:
        msg = (
            f'{path}: incomplete bag: its recorder was killed before closing it; recover what'
            f' it flushed with: crane-wind-sim record --recover {path}'
        )
    raise BagError(msg)


@contextmanager
def _open(path: Path) -> Iterator[AnyReader]:
    """Open one bag with the Jazzy typestore as fallback for bags without definitions."""
    _check_path(path)
    _check_complete(path)
    try:
        reader = AnyReader([path], default_typestore=jazzy_typestore())
        reader.open()
    except Exception as err:  # noqa: BLE001 - storage backends raise many exception types
        msg = f'{path}: cannot open bag: {_problem(err)}'
        raise BagError(msg) from None
    try:
        yield reader
    finally:
        with suppress(Exception):
            reader.close()


def _deserializers(
    path: Path,
    reader: AnyReader,
    topics: Mapping[str, str] | None,
) -> dict[int, Callable[[bytes, str], object]]:
    """Check the selected connections and pick a deserializer for each.

    Messages come out as Jazzy typestore classes when the bag's definition matches Jazzy's,
    so they compare equal to messages built from :func:`jazzy_typestore`.

    """
    jazzy = jazzy_typestore()
    result: dict[int, Callable[[bytes, str], object]] = {}
    for connection in reader.connections:
        topic, msgtype = connection.topic, connection.msgtype
        if topics is not None:
            if topic not in topics:
                continue
            if msgtype != (expected := topics[topic]):
                msg = f'{path}: topic {topic!r} has type {msgtype!r}, expected {expected!r}'
                raise BagError(msg)
        if msgtype in jazzy.fielddefs and (
            not connection.digest or jazzy.hash_rihs01(msgtype) == connection.digest
        ):
            result[id(connection)] = jazzy.deserialize_cdr
        elif msgtype in reader.typestore.fielddefs:
            result[id(connection)] = reader.typestore.deserialize_cdr
        else:
            msg = f'{path}: topic {topic!r}: unknown message type {msgtype!r}'
            raise BagError(msg)
    return result


def _bag_messages(
    path: Path,
    reader: AnyReader,
    deserializers: dict[int, Callable[[bytes, str], object]],
    *,
    raw: bool = False,
) -> Iterator[BagMessage | RawMessage]:
    """Yield the selected messages of one open bag in time order (as bytes if raw)."""
    if not deserializers:
        return
    connections: list[Connection] = [x for x in reader.connections if id(x) in deserializers]
    records = reader.messages(connections=connections)
    last_ns: dict[str, int] = {}
    while True:
        try:
            record = next(records, None)
        except Exception as err:  # noqa: BLE001 - storage backends raise many exception types
            msg = f'{path}: cannot read messages: {_problem(err)}'
            raise BagError(msg) from None
        if record is None:
            return
        connection, time_ns, data = record
        topic, msgtype = connection.topic, connection.msgtype
        if time_ns < last_ns.get(topic, time_ns):
            msg = (
                f'{path}: topic {topic!r}: timestamps out of order,'
                f' {time_ns} ns after {last_ns[topic]} ns'
            )
            raise BagError(msg)
        last_ns[topic] = time_ns
        if raw:
            yield RawMessage(topic, msgtype, time_ns, bytes(data))
            continue
        try:
            message = deserializers[id(connection)](data, msgtype)
        except Exception as err:  # noqa: BLE001 - deserializers raise many exception types
            msg = (
                f'{path}: topic {topic!r} at {time_ns} ns: cannot deserialize {msgtype}:'
                f' {_problem(err)}'
            )
            raise BagError(msg) from None
        yield BagMessage(topic, msgtype, time_ns, message)


def _merged(
    paths: list[Path],
    topics: Mapping[str, str] | None,
    *,
    raw: bool = False,
) -> Iterator[Any]:
    """Yield the selected messages of all bags merged in time order."""
    with ExitStack() as stack:
        sources = []
        for path in paths:
            reader = stack.enter_context(_open(path))
            deserializers = _deserializers(path, reader, topics)
            sources.append(_bag_messages(path, reader, deserializers, raw=raw))
        if len(sources) == 1:
            yield from sources[0]
            return
        # heapq.merge is stable: equal times keep bag order, then the order within the bag.
        yield from heapq.merge(*sources, key=attrgetter('time_ns'))


def read_messages(
    paths: BagPath | Sequence[BagPath],
    *,
    topics: Mapping[str, str] | None = None,
) -> Iterator[BagMessage]:
    """Read messages from one or more bags, merged in time order.

    Every bag is opened and its topics are checked before this returns; the messages are
    read lazily while iterating.

    Args:
        paths: A bag (directory, or bare ``.mcap``/``.db3`` file) or a sequence of bags.
        topics: Topic to expected message type, e.g. ``{'/wind/speed': 'std_msgs/msg/Float64'}``;
            messages on other topics are skipped. ``None`` reads every topic.

    Returns:
        Iterator of messages sorted by time; equal times keep bag order, then file order.

    Raises:
        BagError: A bag is missing, unreadable or corrupt, a selected topic has another type
            than expected, a type is unknown or a message does not deserialize. Raised here
            or while iterating.

    """
    bags = _checked(paths, topics)
    return cast('Iterator[BagMessage]', _merged(bags, topics))


def _checked(paths: BagPath | Sequence[BagPath], topics: Mapping[str, str] | None) -> list[Path]:
    """Open every bag once and check its selected topics."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    bags = [Path(x) for x in paths]
    if not bags:
        msg = 'no bag paths given'
        raise BagError(msg)
    for path in bags:
        with _open(path) as reader:
            _deserializers(path, reader, topics)
    return bags


def read_raw(
    paths: BagPath | Sequence[BagPath],
    *,
    topics: Mapping[str, str] | None = None,
) -> Iterator[RawMessage]:
    """Read messages as CDR bytes from one or more bags, merged in time order.

    The same checks as :func:`read_messages` (types known, topics of the expected types, log
    times in order per topic), except that the bytes are not deserialized.

    Args:
        paths: A bag (directory, or bare ``.mcap``/``.db3`` file) or a sequence of bags.
        topics: Topic to expected message type; messages on other topics are skipped.
            ``None`` reads every topic.

    Returns:
        Iterator of messages sorted by time, as :func:`read_messages` orders them.

    Raises:
        BagError: As :func:`read_messages`, but never for undeserializable bytes.

    """
    bags = _checked(paths, topics)
    return cast('Iterator[RawMessage]', _merged(bags, topics, raw=True))


def bag_info(path: BagPath) -> BagInfo:
    """Describe a bag: its topics with types, counts and offered QoS, its times, its custom data.

    Args:
        path: A bag directory, or a bare ``.mcap``/``.db3`` file.

    Returns:
        The description; topics in the order of the bag's metadata.

    Raises:
        BagError: The bag is missing, unreadable, incomplete or corrupt.

    """
    path = Path(path)
    with _open(path) as reader:
        topics = [
            TopicInfo(
                x.topic,
                x.msgtype,
                x.msgcount,
                list(x.ext.offered_qos_profiles) if isinstance(x.ext, ConnectionExtRosbag2) else [],
                x.digest or '',
            )
            for x in reader.connections
        ]
        count = sum(x.count for x in topics)
        start = reader.start_time if count else 0
        end = reader.end_time - 1 if count else 0
    custom = read_custom_data(path) if path.is_dir() else {}
    return BagInfo(path, topics, count, start, end, custom)


def read_custom_data(path: BagPath) -> dict[str, str]:
    """Read the custom_data key/value pairs of a bag's metadata.

    Args:
        path: A bag directory.

    Returns:
        The custom data; empty if the bag has none.

    Raises:
        BagError: The path is not a readable bag directory or its custom_data is malformed.

    """
    path = Path(path)
    _check_path(path)
    if not path.is_dir():
        msg = f"{path}: custom_data lives in a bag directory's metadata.yaml, not in a bare file"
        raise BagError(msg)
    try:
        with Reader(path) as reader:
            custom = reader.storage.metadata.custom
    except Exception as err:  # noqa: BLE001 - storage backends raise many exception types
        msg = f'{path}: cannot open bag: {_problem(err)}'
        raise BagError(msg) from None
    if custom is None:
        return {}
    if not isinstance(custom, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in custom.items()
    ):
        msg = f'{path}: custom_data is not a mapping of strings: {custom!r}'
        raise BagError(msg)
    return dict(custom)
