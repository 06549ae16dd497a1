"""Many messages into rosbags' MCAP writer at once: the bytes its write() would give, a block at a time.

rosbags' McapWriter.write() builds each message record (opcode 0x05, length, channel id, sequence
0, log and publish time, the data) in Python and closes the pending chunk once it holds more than
1 MiB; close_chunk() then writes the chunk, one message index per channel (in the order the
channels first appear in it) and keeps the chunk's index for the summary. write_block() does the
same with numpy for a whole block of messages: the records of fixed-size messages in one
structured array, the chunk boundaries found from the cumulative record sizes, the message
indexes packed as arrays. The file is the one that write() message by message gives, byte for
byte (test/bag/test_mcap_bulk.py).
"""

from __future__ import annotations

import struct
from collections import defaultdict
from collections.abc import Sequence
from io import BytesIO
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2.storage_mcap import McapWriter

CHUNK_LIMIT = 2**20
"""rosbags closes the pending chunk after the message that takes it past this many bytes."""
RECORD_HEAD = 31
"""Bytes of a message record before its data: opcode, length, channel, sequence, two times."""
_RECORD_HEAD = struct.Struct('<BQHIQQ')
_HEAD = np.dtype([('op', 'u1'), ('length', '<u8'), ('channel', '<u2'), ('sequence', '<u4'),
                  ('log_time', '<u8'), ('publish_time', '<u8')])


class Block(NamedTuple):
    """Messages in write order: channel ids, log times (ns), record sizes and the records' bytes."""

    channels: np.ndarray
    """(m,) channel id of each message."""
    times: np.ndarray
    """(m,) int64 log time of each message, ns."""
    sizes: np.ndarray
    """(m,) int64 size of each message's record (RECORD_HEAD + data)."""
    records: bytes
    """The m message records, back to back."""


def row_records(channels: Sequence[int], times: np.ndarray, payloads: Sequence[np.ndarray]) -> bytes:
    """Return the message records of n rows of fixed-size messages, row by row.

    Row i holds, for each k, a message on channels[k] at times[i] with data payloads[k][i]
    (payloads[k]: (n, size_k) uint8, or any (n,) array of itemsize size_k).
    """
    n = times.shape[0]
    fields = []
    for k, payload in enumerate(payloads):
        size = payload.dtype.itemsize if payload.ndim == 1 else payload.shape[1]
        fields += [(f'h{k}', _HEAD), (f'd{k}', f'V{size}')]
    rows = np.empty(n, dtype=np.dtype(fields))
    for k, (channel, payload) in enumerate(zip(channels, payloads, strict=True)):
        head = rows[f'h{k}']
        size = rows.dtype[f'd{k}'].itemsize
        head['op'] = 0x05
        head['length'] = 22 + size
        head['channel'] = channel
        head['sequence'] = 0
        head['log_time'] = times
        head['publish_time'] = times
        rows[f'd{k}'] = np.ascontiguousarray(payload).view(f'V{size}').reshape(n)
    return rows.tobytes()


def single_record(channel: int, time_ns: int, data: bytes) -> bytes:
    """Return one message record, as McapWriter.write() builds it."""
    return _RECORD_HEAD.pack(0x05, 22 + len(data), channel, 0, time_ns, time_ns) + data


def _u64(value: int) -> bytes:
    return value.to_bytes(8, 'little')


def _string(text: str) -> bytes:
    data = text.encode()
    return len(data).to_bytes(4, 'little') + data


def _record(op: int, body: bytes) -> bytes:
    return op.to_bytes(1, 'little') + _u64(len(body)) + body


def _close_chunk(storage: McapWriter, body: bytes, channels: np.ndarray, times: np.ndarray,
                 offsets: np.ndarray) -> None:
    """Write a chunk of the messages (channel, time, offset in body) as McapWriter.close_chunk()."""
    start, end = int(times.min()), int(times.max())
    compressed = storage.compressor(body)
    rec = (_u64(start) + _u64(end) + _u64(len(body)) + (0).to_bytes(4, 'little')
           + _string(storage.compression) + _u64(len(compressed)) + compressed)
    bio = storage.bio
    chunk_start = bio.tell()
    bio.write(_record(0x06, rec))
    chunk_end = bio.tell()
    _, first = np.unique(channels, return_index=True)
    index = []
    for cid in channels[np.sort(first)].tolist():
        mine = channels == cid
        pairs = np.empty((int(mine.sum()), 2), dtype='<u8')
        pairs[:, 0] = times[mine]
        pairs[:, 1] = offsets[mine]
        index.append((cid, bio.tell()))
        bio.write(_record(0x07, cid.to_bytes(2, 'little') + (pairs.size * 8).to_bytes(4, 'little') + pairs.tobytes()))
    summary = BytesIO()
    summary.write(_u64(start) + _u64(end) + _u64(chunk_start) + _u64(chunk_end - chunk_start))
    summary.write((len(index) * 10).to_bytes(4, 'little'))
    for cid, offset in index:
        summary.write(cid.to_bytes(2, 'little') + _u64(offset))
    summary.write(_u64(bio.tell() - chunk_end) + _string(storage.compression) + _u64(len(compressed)) + _u64(len(body)))
    storage.chunks.append(summary)


def write_block(writer: Writer, block: Block) -> None:
    """Write a block of messages into an open rosbags MCAP writer, as its write() one by one would.

    The counts and time ranges of the writer and its storage are updated as write() updates them.
    """
    from rosbags.rosbag2.storage_mcap import PendingChunk

    storage: Any = writer.storage  # rosbags' McapWriter, typed as its base
    m = block.channels.shape[0]
    if m == 0:
        return
    channels = block.channels.astype(np.int64)
    times = block.times.astype(np.int64)
    ends = np.cumsum(block.sizes)  # end of each record in the block
    records = memoryview(block.records)
    pending = storage.chunk
    base = 0  # records of the block before this one are in closed chunks
    i = 0
    while i < m:
        c0 = pending.bio.tell()
        # The first record that takes the chunk past the limit closes it.
        last = int(np.searchsorted(ends, base + CHUNK_LIMIT - c0, side='right'))
        if last >= m:
            break
        cut = last + 1
        old = [(cid, ts, off) for cid, msgs in pending.msgs.items() for ts, off in msgs]
        old_order = list(pending.msgs)
        sel = slice(i, cut)
        offs = c0 + (ends[sel] - block.sizes[sel]) - base
        body = pending.bio.getvalue() + bytes(records[base:int(ends[last])])
        if old:
            arr = np.array(old, dtype=np.int64)
            # Channels already in the pending chunk come first, in their order, as in a dict.
            rank = {cid: r for r, cid in enumerate(old_order)}
            ch = np.concatenate([arr[:, 0], channels[sel]])
            ts = np.concatenate([arr[:, 1], times[sel]])
            of = np.concatenate([arr[:, 2], offs])
            order = np.argsort([rank.get(c, len(rank)) for c in ch.tolist()], kind='stable')
            ch, ts, of = ch[order], ts[order], of[order]
            ts_all = ts
        else:
            ch, ts, of = channels[sel], times[sel], offs
            ts_all = ts
        _close_chunk(storage, body, ch, ts_all, of)
        pending = storage.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
        base = int(ends[last])
        i = cut
    if i < m:
        c0 = pending.bio.tell()
        sel = slice(i, m)
        offs = c0 + (ends[sel] - block.sizes[sel]) - base
        pending.bio.write(records[base:])
        for cid, ts, off in zip(channels[sel].tolist(), times[sel].tolist(), offs.tolist(), strict=True):
            pending.msgs[cid].append((ts, off))
        pending.message_start_time = min(pending.message_start_time, int(times[sel].min()))
        pending.message_end_time = max(pending.message_end_time, int(times[sel].max()))
    lo, hi = int(times.min()), int(times.max())
    storage.message_start_time = min(storage.message_start_time, lo)
    storage.message_end_time = max(storage.message_end_time, hi)
    writer.min_timestamp = min(writer.min_timestamp, lo)
    writer.max_timestamp = max(writer.max_timestamp, hi)
    cids, counts = np.unique(channels, return_counts=True)
    for cid, count in zip(cids.tolist(), counts.tolist(), strict=True):
        storage.channel_stats[cid] += count
        writer.counts[cid] += count
