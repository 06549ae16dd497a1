"""Write rosbag2 bags (metadata version 9): atomically, or streamed with flushes for recording."""

from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import yaml
from rosbags.interfaces import ConnectionExtRosbag2
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

from ..errors import BagError, one_line
from ..messages.typestore import jazzy_typestore
from .qos import DEFAULT_QOS, parse_qos

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from types import TracebackType
    from typing import Self

    from rosbags.interfaces import Connection

Storage = Literal['mcap', 'sqlite3']
Compression = Literal['zstd', 'lz4']
COMPRESSIONS: tuple[Compression, ...] = ('zstd', 'lz4')
"""MCAP chunk compressions the writer offers."""

#: rosbag2 metadata version written (ROS 2 Jazzy's).
METADATA_VERSION: Literal[9] = 9

_PLUGINS: dict[str, StoragePlugin] = {
    'mcap': StoragePlugin.MCAP,
    'sqlite3': StoragePlugin.SQLITE3,
}

#: custom_data key that marks a streamed bag whose writer has not closed it (still recording,
#: or killed): its metadata.yaml is the snapshot of the last flush. A closed bag lacks the key.
STATE_KEY = 'crane_wind_sim.bag.state'
STATE_RECORDING = 'recording'
SNAPSHOT_DUMPER: type[yaml.SafeDumper] = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
"""YAML dumper of the flush snapshots: libyaml's where PyYAML has it (a tenth of the time)."""


def is_being_written(path: str | os.PathLike[str]) -> bool:
    """Tell whether a live streamed :class:`BagWriter` holds the bag directory's lock.

    Args:
        path: A bag directory.

    Returns:
        True while a process has it open for writing; a killed writer's lock is gone.

    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        os.close(fd)
    return False


def _is_replaceable(path: Path) -> bool:
    """Tell whether an existing path is a bag directory (or an empty one) that may be replaced."""
    if path.is_symlink() or not path.is_dir():
        return False
    return (path / 'metadata.yaml').is_file() or not any(path.iterdir())


class BagWriter:
    """Rosbag2 writer that only ever shows a complete bag under its final path (by default).

    Atomic (the default): the bag is written inside a hidden sibling directory
    ``.<name>.partial-<pid>-<random>`` and moved to ``path`` by :meth:`close`. Leaving the
    ``with`` block by an exception (or calling :meth:`abort`) removes the partial directory, so
    nothing is left behind.

    Streamed (``atomic=False``, what a recorder wants): the bag is written straight at ``path``,
    as ``ros2 bag record`` does. :meth:`open` and every :meth:`flush` write a metadata.yaml
    snapshot marked ``custom_data[STATE_KEY] = 'recording'``; :meth:`flush` also hands the
    storage's buffered messages to the operating system (MCAP: closes the pending chunk; sqlite3:
    commits). A killed process therefore leaves every message written before its last flush in
    the storage file, and :func:`~crane_wind_sim.bag.recover.recover` makes it a complete bag.
    Leaving the ``with`` block by an exception closes the bag complete with what it holds.

    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        storage: Storage = 'mcap',
        custom_data: Mapping[str, str] | None = None,
        overwrite: bool = False,
        atomic: bool = True,
        compress: bool = False,
        compression: Compression | None = None,
    ) -> None:
        """Initialize the writer; nothing is created before :meth:`open`.

        Args:
            path: Final bag directory.
            storage: Storage plugin, ``'mcap'`` or ``'sqlite3'``.
            custom_data: String key/value pairs stored in the bag metadata.
            overwrite: Replace an existing bag directory (or empty directory) at ``path``; a
                streamed writer removes it at :meth:`open`, an atomic one at :meth:`close`.
            atomic: Write in a hidden partial directory and move it to ``path`` when closed;
                ``False`` streams straight to ``path`` (see the class docstring).
            compress: Compress MCAP chunks with zstd (storage-internal, which ``ros2 bag``,
                rosbags and the mcap reader read transparently); MCAP only. The same as
                ``compression='zstd'``.
            compression: Compress MCAP chunks with ``'zstd'`` or ``'lz4'`` (LZ4 frames, as
                the MCAP specification has them); MCAP only; ``None``: none unless compress.

        Raises:
            BagError: Unknown storage or compression, compression of sqlite3, non-string
                custom data, or ``path`` exists and may not be replaced.

        """
        self.path = Path(path)
        if storage not in _PLUGINS:
            msg = f'{self.path}: unknown storage {storage!r}, expected one of {sorted(_PLUGINS)}'
            raise BagError(msg)
        if compression is not None and compression not in COMPRESSIONS:
            msg = f'{self.path}: unknown compression {compression!r}, expected one of {list(COMPRESSIONS)}'
            raise BagError(msg)
        if compress and compression is None:
            compression = 'zstd'
        compress = compression is not None
        if compress and storage != 'mcap':
            msg = f'{self.path}: compression needs mcap storage, not {storage!r}'
            raise BagError(msg)
        custom = dict(custom_data or {})
        for key, value in custom.items():
            self._check_custom(key, value)
        self.storage: Storage = storage
        self.custom_data = custom
        self.overwrite = overwrite
        self.atomic = atomic
        self.compress = compress
        self.compression = compression
        self._check_target()

        self._partial: Path | None = None
        self._lock_fd: int | None = None
        self._writer: Writer | None = None
        self._connections: dict[str, Connection] = {}
        self._last_time_ns: dict[str, int] = {}

    def _check_custom(self, key: object, value: object) -> None:
        """Refuse a custom_data pair that is not str to str."""
        if not isinstance(key, str) or not isinstance(value, str):
            msg = f'{self.path}: custom_data must map str to str, got {key!r}: {value!r}'
            raise BagError(msg)

    def set_custom_data(self, key: str, value: str) -> None:
        """Set a custom_data pair; allowed before and while open.

        Raises:
            BagError: The key or value is not a string.

        """
        self._check_custom(key, value)
        self.custom_data[key] = value
        if self._writer is not None:
            self._writer.set_custom_data(key, value)

    @property
    def is_open(self) -> bool:
        """Tell whether the writer is open."""
        return self._writer is not None

    def _check_target(self) -> None:
        """Refuse a final path that exists unless it may be overwritten."""
        if not (self.path.exists() or self.path.is_symlink()):
            return
        if not self.overwrite:
            msg = f'{self.path}: exists already, not overwriting (--overwrite replaces it)'
            raise BagError(msg)
        if not _is_replaceable(self.path):
            msg = f'{self.path}: exists and is not a bag directory, not overwriting'
            raise BagError(msg)

    def open(self) -> None:
        """Create the partial bag directory and open its storage.

        Raises:
            BagError: Already open, or the directory cannot be created.

        """
        if self._writer is not None:
            msg = f'{self.path}: bag writer is already open'
            raise BagError(msg)
        self._check_target()
        self._connections.clear()
        self._last_time_ns.clear()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self.atomic:
                prefix = f'.{self.path.name}.partial-{os.getpid()}-'
                self._partial = Path(tempfile.mkdtemp(prefix=prefix, dir=self.path.parent))
                where = self._partial / self.path.name
            else:
                if self.path.exists() or self.path.is_symlink():
                    shutil.rmtree(self.path)  # _check_target allowed it: a bag, overwrite=True
                where = self.path
            writer = Writer(where, version=METADATA_VERSION, storage_plugin=_PLUGINS[self.storage])
            if self.compress:
                writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            for key, value in self.custom_data.items():
                writer.set_custom_data(key, value)
            writer.open()
            if self.compression == 'lz4':
                # rosbags writes zstd chunks only; its reader, like the mcap reader, reads lz4 ones.
                import lz4.frame

                storage = writer.storage
                assert isinstance(storage, McapWriter)
                storage.compression = 'lz4'
                storage.compressor = lz4.frame.compress
            if not self.atomic:
                self._lock_fd = os.open(self.path, os.O_RDONLY | os.O_DIRECTORY)
                fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except (OSError, WriterError) as err:
            self._remove_partial()
            self._unlock()
            msg = f'{self.path}: cannot create bag: {err}'
            raise BagError(msg) from None
        self._writer = writer
        if not self.atomic:
            self._write_snapshot()

    def _unlock(self) -> None:
        """Release a streamed bag's directory lock."""
        fd, self._lock_fd = self._lock_fd, None
        if fd is not None:
            os.close(fd)

    def _open_writer(self) -> Writer:
        """Return the open rosbags writer."""
        if self._writer is None:
            msg = f'{self.path}: bag writer is not open'
            raise BagError(msg)
        return self._writer

    def add_topic(self, topic: str, msgtype: str, *, qos: str | None = None) -> None:
        """Register a topic before writing to it.

        Args:
            topic: Topic name, e.g. ``'/wind/speed'``.
            msgtype: ROS 2 Jazzy message type, e.g. ``'std_msgs/msg/Float64'``.
            qos: Offered QoS profiles as rosbag2 writes them in metadata version 9 (a YAML
                list, see :func:`qos_profile`); ``None`` means :data:`DEFAULT_QOS`.

        Raises:
            BagError: Writer not open, topic already added, unknown type or invalid QoS.

        """
        writer = self._open_writer()
        if topic in self._connections:
            have = self._connections[topic].msgtype
            msg = f'{self.path}: topic {topic!r} was already added with type {have!r}'
            raise BagError(msg)
        typestore = jazzy_typestore()
        if msgtype not in typestore.fielddefs:
            msg = f'{self.path}: topic {topic!r}: unknown message type {msgtype!r}'
            raise BagError(msg)
        try:
            profiles = parse_qos(DEFAULT_QOS if qos is None else qos)
        except BagError as err:
            msg = f'{self.path}: topic {topic!r}: {err}'
            raise BagError(msg) from None
        try:
            connection = writer.add_connection(
                topic,
                msgtype,
                typestore=typestore,
                offered_qos_profiles=profiles,
            )
        except WriterError as err:
            msg = f'{self.path}: topic {topic!r}: {err}'
            raise BagError(msg) from None
        self._connections[topic] = connection

    def write(self, topic: str, time_ns: int, msg: object) -> None:
        """Serialize a message to CDR and write it.

        Args:
            topic: A topic added with :meth:`add_topic`.
            time_ns: Log time (ns); not earlier than the previous message on this topic.
            msg: A rosbags message of the topic's type (from :func:`jazzy_typestore`).

        Raises:
            BagError: Unknown topic, wrong message type, bad time or serialization failure.

        """
        connection = self._connection(topic)
        msgtype = getattr(msg, '__msgtype__', None)
        if msgtype != connection.msgtype:
            text = (
                f'{self.path}: topic {topic!r}: message type {msgtype!r},'
                f' expected {connection.msgtype!r}'
            )
            raise BagError(text)
        try:
            data = jazzy_typestore().serialize_cdr(msg, connection.msgtype)
        except Exception as err:  # noqa: BLE001 - rosbags raises struct, type and value errors
            problem = one_line(err)
            text = f'{self.path}: topic {topic!r}: cannot serialize {msgtype}: {problem}'
            raise BagError(text) from None
        self._write(connection, time_ns, data)

    def write_raw(self, topic: str, time_ns: int, data: bytes | bytearray | memoryview) -> None:
        """Write an already CDR-serialized message.

        Args:
            topic: A topic added with :meth:`add_topic`.
            time_ns: Log time (ns); not earlier than the previous message on this topic.
            data: CDR bytes, including the 4-byte encapsulation header.

        Raises:
            BagError: Unknown topic or bad time.

        """
        self._write(self._connection(topic), time_ns, bytes(data))

    def write_rows(
        self,
        topics: Sequence[str],
        times: np.ndarray,
        payloads: Sequence[np.ndarray],
        extras: Sequence[tuple[int, str, int, bytes]] = (),
    ) -> None:
        """Write rows of fixed-size CDR messages, with single messages between them, in one go.

        The bag is the one that write_raw() called message by message in the same order gives,
        byte for byte; MCAP writes the whole block with numpy (see mcap_bulk).

        Args:
            topics: Added topics; row i holds a message on each, in this order.
            times: (n,) log time of each row, ns (int).
            payloads: Per topic, (n, size) uint8 (or (n,) of that itemsize): row i's CDR bytes.
            extras: (row, topic, time_ns, data), sorted by row: written before that row's
                messages (row n: after the last row).

        Raises:
            BagError: Unknown topic or a log time out of order.

        """
        from . import mcap_bulk

        times = np.asarray(times, dtype=np.int64)
        n = times.shape[0]
        connections = [self._connection(t) for t in topics]
        extra_conn = [self._connection(t) for _, t, _, _ in extras]
        k = len(topics)
        sizes_row = np.array(
            [p.dtype.itemsize if p.ndim == 1 else p.shape[1] for p in payloads], dtype=np.int64,
        ) + mcap_bulk.RECORD_HEAD
        channels = np.tile(np.array([c.id for c in connections], dtype=np.int64), n)
        stamps = np.repeat(times, k)
        sizes = np.tile(sizes_row, n)
        if extras:
            where = np.array([row for row, _, _, _ in extras], dtype=np.int64) * k
            channels = np.insert(channels, where, [c.id for c in extra_conn])
            stamps = np.insert(stamps, where, [t for _, _, t, _ in extras])
            sizes = np.insert(sizes, where, [len(d) + mcap_bulk.RECORD_HEAD for _, _, _, d in extras])
        self._check_times({c.id: c.topic for c in (*connections, *extra_conn)}, channels, stamps)
        if isinstance(self._open_writer().storage, McapWriter):
            rows = memoryview(mcap_bulk.row_records([c.id for c in connections], times, payloads))
            width = int(sizes_row.sum())
            pieces: list[bytes | memoryview] = []
            done = 0
            for (row, _, t, data), c in zip(extras, extra_conn, strict=True):
                pieces.append(rows[done * width:row * width])
                pieces.append(mcap_bulk.single_record(c.id, t, bytes(data)))
                done = row
            pieces.append(rows[done * width:])
            block = mcap_bulk.Block(channels, stamps, sizes, b''.join(pieces))
            try:
                mcap_bulk.write_block(self._open_writer(), block)
            except OSError as err:
                msg = f'{self.path}: cannot write: {err}'
                raise BagError(msg) from None
        else:
            it = iter(zip(extras, extra_conn, strict=True))
            nxt = next(it, None)
            for i in range(n + 1):
                while nxt is not None and nxt[0][0] == i:
                    (_, _, t, data), c = nxt
                    self._write(c, t, bytes(data))
                    nxt = next(it, None)
                if i < n:
                    for c, p in zip(connections, payloads, strict=True):
                        self._write(c, int(times[i]), p[i].tobytes())
            return
        for cid, topic in {c.id: c.topic for c in (*connections, *extra_conn)}.items():
            self._last_time_ns[topic] = int(stamps[channels == cid].max())

    def _check_times(self, topics: Mapping[int, str], channels: np.ndarray, stamps: np.ndarray) -> None:
        """Refuse log times out of [0, 2**63) or earlier than a previous one on their topic."""
        if stamps.size and (stamps.min() < 0):
            msg = f'{self.path}: time_ns {int(stamps.min())} is not an int in [0, 2**63)'
            raise BagError(msg)
        for cid, topic in topics.items():
            t = stamps[channels == cid]
            last = self._last_time_ns.get(topic, 0)
            if t.size and (t[0] < last or np.any(np.diff(t) < 0)):
                msg = f'{self.path}: topic {topic!r}: log times out of order (or before the previous {last})'
                raise BagError(msg)

    def _connection(self, topic: str) -> Connection:
        """Return the connection of an added topic."""
        self._open_writer()
        if (connection := self._connections.get(topic)) is None:
            msg = f'{self.path}: topic {topic!r} was not added (call add_topic first)'
            raise BagError(msg)
        return connection

    def _write(self, connection: Connection, time_ns: int, data: bytes | memoryview) -> None:
        """Check the log time and write the record."""
        topic = connection.topic
        if isinstance(time_ns, bool) or not isinstance(time_ns, int) or not 0 <= time_ns < 2**63:
            msg = f'{self.path}: topic {topic!r}: time_ns {time_ns!r} is not an int in [0, 2**63)'
            raise BagError(msg)
        if time_ns < (last := self._last_time_ns.get(topic, 0)):
            msg = f'{self.path}: topic {topic!r}: time_ns {time_ns} is before the previous {last}'
            raise BagError(msg)
        try:
            self._open_writer().write(connection, time_ns, data)
        except (OSError, WriterError) as err:
            msg = f'{self.path}: topic {topic!r}: cannot write: {err}'
            raise BagError(msg) from None
        self._last_time_ns[topic] = time_ns

    def flush(self) -> None:
        """Hand every message written so far to the operating system.

        After this returns, a killed process (SIGKILL) loses none of them: MCAP closes its
        pending chunk and flushes the file, sqlite3 commits its transaction. A streamed writer
        then rewrites the metadata.yaml snapshot. Data reach the disk when the OS writes them
        back (no fsync: a power cut may lose more).

        Raises:
            BagError: Writer not open, or the storage cannot be flushed.

        """
        writer = self._open_writer()
        storage = writer.storage
        try:
            if isinstance(storage, McapWriter):
                if storage.chunk.msgs:
                    storage.close_chunk()
                storage.bio.flush()
            elif isinstance(storage, Sqlite3Writer):
                storage.conn.commit()
            else:  # pragma: no cover - rosbags has only these two writers
                msg = f'{self.path}: cannot flush storage {type(storage).__name__}'
                raise BagError(msg)
        except (OSError, WriterError) as err:
            msg = f'{self.path}: cannot flush: {err}'
            raise BagError(msg) from None
        except Exception as err:  # noqa: BLE001 - sqlite3 raises its own error classes
            msg = f'{self.path}: cannot flush: {type(err).__name__}: {err}'
            raise BagError(msg) from None
        if not self.atomic:
            self._write_snapshot()

    def _snapshot(self, writer: Writer) -> dict[str, Any]:
        """Build the metadata rosbags will write at close, as of now, marked as recording."""
        assert writer.storage is not None
        count = sum(writer.counts.values())
        start = writer.min_timestamp if count else 0
        duration = max(0, writer.max_timestamp - writer.min_timestamp) if count else 0
        name = writer.storage.path.name
        custom = {**writer.custom_data, STATE_KEY: STATE_RECORDING}
        return {
            'rosbag2_bagfile_information': {
                'version': METADATA_VERSION,
                'storage_identifier': self.storage,
                'relative_file_paths': [name],
                'duration': {'nanoseconds': duration},
                'starting_time': {'nanoseconds_since_epoch': start},
                'message_count': count,
                'topics_with_message_count': [
                    {
                        'topic_metadata': {
                            'name': x.topic,
                            'type': x.msgtype,
                            'serialization_format': x.ext.serialization_format,
                            'offered_qos_profiles': dump_qos_v9(x.ext.offered_qos_profiles),
                            'type_description_hash': x.digest,
                        },
                        'message_count': writer.counts[x.id],
                    }
                    for x in writer.connections
                    if isinstance(x.ext, ConnectionExtRosbag2)
                ],
                'compression_format': '',
                'compression_mode': '',
                'files': [
                    {
                        'path': name,
                        'starting_time': {'nanoseconds_since_epoch': start},
                        'duration': {'nanoseconds': duration},
                        'message_count': count,
                    },
                ],
                'custom_data': custom,
                'ros_distro': 'rosbags',
            },
        }

    def _write_snapshot(self) -> None:
        """Replace metadata.yaml atomically by the snapshot of now."""
        writer = self._open_writer()
        target = self.path / 'metadata.yaml'
        tmp = target.with_name('.metadata.yaml.tmp')
        try:
            tmp.write_text(yaml.dump(self._snapshot(writer), Dumper=SNAPSHOT_DUMPER, sort_keys=False), 'utf-8')
            tmp.replace(target)
        except OSError as err:
            msg = f'{self.path}: cannot write metadata.yaml: {err}'
            raise BagError(msg) from None

    def close(self) -> None:
        """Finish the bag: write its index and metadata, and move it to its final path.

        Raises:
            BagError: Writer not open, or the bag cannot be finished or moved; an atomic
                writer's partial directory is removed then, a streamed bag keeps what its last
                flush wrote.

        """
        writer = self._open_writer()
        self._writer = None
        if not self.atomic:
            try:
                writer.close()
            except (OSError, WriterError) as err:
                msg = f'{self.path}: cannot finish bag: {err}'
                raise BagError(msg) from None
            finally:
                self._unlock()
            return
        assert self._partial is not None
        try:
            writer.close()
            self._check_target()
            replaced = self._partial / f'{self.path.name}.replaced'
            if self.path.exists() or self.path.is_symlink():
                self.path.rename(replaced)
            try:
                (self._partial / self.path.name).rename(self.path)
            except OSError:
                if replaced.exists():
                    replaced.rename(self.path)
                raise
        except (OSError, WriterError) as err:
            msg = f'{self.path}: cannot finish bag: {err}'
            raise BagError(msg) from None
        finally:
            self._remove_partial()

    def abort(self) -> None:
        """Discard the bag.

        An atomic writer leaves the final path untouched; a streamed one removes its bag
        directory. The storage's own error on abort (the disk that failed the write is still
        full) is not raised: the error that led here is the one to report.

        """
        writer, self._writer = self._writer, None
        try:
            if writer is not None:
                writer.abort()
        except OSError:
            pass  # the storage failing again (a full disk): what it wrote is removed below
        finally:
            self._remove_partial()
            self._unlock()
            if not self.atomic and writer is not None:
                shutil.rmtree(self.path, ignore_errors=True)

    def _remove_partial(self) -> None:
        """Delete the partial directory, with whatever it still holds."""
        partial, self._partial = self._partial, None
        if partial is not None:
            shutil.rmtree(partial, ignore_errors=True)

    def __enter__(self) -> Self:
        """Open the writer."""
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc_val: BaseException | None,
        exc_tb: TracebackType | None,
    ) -> None:
        """Close the writer; if the block raised, abort an atomic one, close a streamed one."""
        if exc_type is None:
            self.close()
        elif self.atomic:
            self.abort()
        elif self._writer is not None:
            try:
                self.close()
            except BagError:
                pass  # what the last flush wrote stays recoverable
