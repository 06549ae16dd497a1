"""Recover a streamed bag whose recorder was killed: keep every message its last flush wrote.

A streamed :class:`~crane_wind_sim.bag.writer.BagWriter` (what ``crane-wind-sim record`` uses)
writes straight to the bag's final path, as ``ros2 bag record`` does, and flushes its storage
every flush interval. Killed (SIGKILL, the OOM killer), it leaves a bag whose
metadata.yaml is the snapshot of its last flush, marked ``recording``, and whose storage file
ends after the last flushed message (MCAP: without its summary and footer; sqlite3: with a hot
journal of the transaction in progress). Readers refuse such a bag and name this remedy;
:func:`recover` reads what the storage holds up to the first incomplete record and rewrites the
bag complete in place (what ``ros2 bag reindex`` does for rosbag2).
"""

from __future__ import annotations

import builtins
import mmap
import sqlite3
import struct
from contextlib import closing
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import yaml
from rosbags.rosbag2.storage_mcap import decompress

from ..errors import BagError
from .keys import RECOVERED_KEY
from .writer import STATE_KEY, STATE_RECORDING, BagWriter, is_being_written

if TYPE_CHECKING:
    from collections.abc import Iterator

    from .writer import Storage


_MCAP_MAGIC = b'\x89MCAP0\r\n'
_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 0x03, 0x04, 0x05, 0x06


class Recovered(NamedTuple):
    """What :func:`recover` saved."""

    path: Path
    messages: int
    topics: int
    last_time_ns: int | None
    """Log time of the last message saved, None if none."""


class _Topic(NamedTuple):
    name: str
    msgtype: str
    qos: str


def _snapshot(path: Path) -> dict[str, object]:
    """Return the bag's metadata snapshot, checking it is an unclosed streamed bag."""
    meta = path / 'metadata.yaml'
    if not path.is_dir() or not meta.is_file():
        msg = f'{path}: not a bag directory with metadata.yaml, nothing to recover'
        raise BagError(msg)
    try:
        info = yaml.safe_load(meta.read_text(encoding='utf-8'))['rosbag2_bagfile_information']
        custom = info.get('custom_data') or {}
        files = list(info['relative_file_paths'])
        storage = info['storage_identifier']
    except KeyError as err:
        msg = f'{path}: metadata.yaml is not rosbag2 metadata: it lacks the key {err}'
        raise BagError(msg) from None
    except Exception as err:  # noqa: BLE001 - any malformed metadata is reported the same way
        msg = f'{path}: metadata.yaml is not rosbag2 metadata: {type(err).__name__}: {err}'
        raise BagError(msg) from None
    if custom.get(STATE_KEY) != STATE_RECORDING:
        msg = f'{path}: complete bag (closed by its writer), nothing to recover'
        raise BagError(msg)
    if is_being_written(path):
        msg = f'{path}: still being recorded (a running recorder holds it); stop it first'
        raise BagError(msg)
    if storage not in ('mcap', 'sqlite3') or len(files) != 1:
        msg = f'{path}: cannot recover storage {storage!r} with files {files!r}'
        raise BagError(msg)
    return {'custom': dict(custom), 'file': path / Path(files[0]).name, 'storage': storage}


class _Cut(Exception):
    """The file ends inside a record."""


class _Fields:
    """Read MCAP's little-endian fields from a bytes buffer."""

    def __init__(self, data: Any) -> None:
        self.data, self.at = data, 0

    def take(self, size: int) -> bytes:
        if self.at + size > len(self.data):
            raise _Cut
        out = self.data[self.at:self.at + size]
        self.at += size
        return out

    def int(self, fmt: str) -> int:
        (value,) = struct.unpack(f'<{fmt}', self.take(struct.calcsize(fmt)))
        return int(value)

    def string(self) -> str:
        return self.take(self.int('I')).decode()

    def records(self) -> Iterator[tuple[builtins.int, bytes]]:
        """Yield (opcode, content) of the records that follow, to the first cut-off one."""
        while self.at < len(self.data):
            try:
                op = self.int('B')
                content = self.take(self.int('Q'))
            except _Cut:
                return
            yield op, content


def _mcap_records(path: Path) -> Iterator[_Topic | tuple[str, int, bytes]]:
    """Yield the topics and messages of an MCAP file up to its first incomplete record.

    The file of a killed writer has no summary or footer, so it is scanned record by record
    (rosbags' reader needs the footer): schemas, channels and messages, in and out of chunks.
    """
    with path.open('rb') as stream:
        if path.stat().st_size < len(_MCAP_MAGIC) or stream.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
            msg = f'{path}: not an MCAP file (no magic)'
            raise BagError(msg)
        with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as data:
            yield from _scan_mcap(path, data)


def _scan_mcap(path: Path, data: Any) -> Iterator[_Topic | tuple[str, int, bytes]]:
    """Scan the records of an MCAP file's bytes (after its magic)."""
    schemas: dict[int, str] = {}
    channels: dict[int, str] = {}

    def scan(records: Iterator[tuple[int, bytes]]) -> Iterator[_Topic | tuple[str, int, bytes]]:
        for op, content in records:
            f = _Fields(content)
            try:
                if op == _SCHEMA:
                    sid = f.int('H')
                    schemas[sid] = f.string()
                elif op == _CHANNEL:
                    cid, sid, topic = f.int('H'), f.int('H'), f.string()
                    f.string()  # message encoding
                    meta = _Fields(f.take(f.int('I')))
                    pairs = {}
                    while meta.at < len(meta.data):
                        key = meta.string()
                        pairs[key] = meta.string()
                    if sid not in schemas:
                        msg = f'{path}: channel {topic!r} names unknown schema {sid}'
                        raise BagError(msg)
                    if channels.get(cid) == topic:
                        continue  # MCAP allows a channel record again (in a later chunk): the same channel
                    channels[cid] = topic
                    yield _Topic(topic, schemas[sid], pairs.get('offered_qos_profiles', ''))
                elif op == _MESSAGE:
                    cid = f.int('H')
                    f.int('I')  # sequence
                    log_time = f.int('Q')
                    f.int('Q')  # publish time
                    if cid not in channels:
                        msg = f'{path}: message on unknown channel {cid}'
                        raise BagError(msg)
                    yield channels[cid], log_time, bytes(f.data[f.at:])
                elif op == _CHUNK:
                    f.take(16)  # message start and end times
                    size, crc = f.int('Q'), f.int('I')
                    compression = f.string()
                    body = f.take(f.int('Q'))
                    try:
                        raw = decompress(body, compression, size, crc)
                    except Exception:  # noqa: BLE001 - a damaged last chunk ends the readable part
                        return
                    yield from scan(_Fields(raw).records())
            except _Cut:
                return

    fields = _Fields(data)
    fields.at = len(_MCAP_MAGIC)
    yield from scan(fields.records())


def _sqlite_records(path: Path) -> Iterator[_Topic | tuple[str, int, bytes]]:
    """Yield the committed topics and messages of a rosbag2 sqlite3 database."""
    try:
        # A read-write connection rolls back the hot journal of the killed transaction.
        with closing(sqlite3.connect(path)) as conn:
            topics = {}
            for tid, name, msgtype, qos in conn.execute(
                'SELECT id, name, type, offered_qos_profiles FROM topics ORDER BY id'
            ):
                topics[tid] = name
                yield _Topic(name, msgtype, qos)
            for tid, time_ns, data in conn.execute(
                'SELECT topic_id, timestamp, data FROM messages ORDER BY id'
            ):
                if tid not in topics:
                    msg = f'{path}: message on unknown topic id {tid}'
                    raise BagError(msg)
                yield topics[tid], time_ns, bytes(data)
    except sqlite3.Error as err:
        msg = f'{path}: cannot read database: {err}'
        raise BagError(msg) from None


def recover(path: str | Path) -> Recovered:
    """Rewrite a killed recording complete, with every message its storage holds intact.

    Args:
        path: The bag directory a streamed writer left.

    Returns:
        What was saved. The bag's custom_data keeps the recording's and gains
        :data:`~crane_wind_sim.bag.keys.RECOVERED_KEY`.

    Raises:
        BagError: Not an unclosed streamed bag, still being recorded, or unreadable.

    """
    path = Path(path)
    snap = _snapshot(path)
    storage_file = snap['file']
    assert isinstance(storage_file, Path)
    if not storage_file.is_file():
        msg = f'{path}: storage file {storage_file.name} is missing, nothing to recover'
        raise BagError(msg)
    storage: Storage = 'mcap' if snap['storage'] == 'mcap' else 'sqlite3'
    custom = dict(snap['custom'])  # type: ignore[call-overload]
    custom.pop(STATE_KEY, None)
    records = _mcap_records(storage_file) if storage == 'mcap' else _sqlite_records(storage_file)
    count, topics, last = 0, 0, None
    writer = BagWriter(path, storage=storage, custom_data=custom, overwrite=True)
    with writer:
        for record in records:
            if isinstance(record, _Topic):
                writer.add_topic(record.name, record.msgtype, qos=record.qos or None)
                topics += 1
                continue
            topic, time_ns, data = record
            writer.write_raw(topic, time_ns, data)
            count += 1
            last = time_ns if last is None else max(last, time_ns)
        writer.set_custom_data(
            RECOVERED_KEY, f'{count} messages saved from a recording killed before closing'
        )
    return Recovered(path, count, topics, last)
