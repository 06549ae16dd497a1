"""BagWriter.write_rows against write_raw message by message: the same bag, byte for byte."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from crane_wind_sim.bag import BagWriter, read_raw
from crane_wind_sim.errors import BagError

TOPICS = {'/a': 'geometry_msgs/msg/Vector3Stamped', '/b': 'std_msgs/msg/Float64', '/c': 'std_msgs/msg/String'}


def _rows(n: int, seed: int) -> tuple[np.ndarray, list[np.ndarray], list[tuple[int, str, int, bytes]]]:
    rng = np.random.default_rng(seed)
    times = np.sort(rng.integers(0, 10**9, n)).astype(np.int64)
    payloads = [rng.integers(0, 256, (n, 60), dtype=np.uint8), rng.integers(0, 256, (n, 12), dtype=np.uint8)]
    rows = np.sort(rng.integers(0, n + 1, n // 3))
    extras = [(int(r), '/c', int(times[min(r, n - 1)] if r < n else times[-1]),
               rng.integers(0, 256, int(rng.integers(8, 400)), dtype=np.uint8).tobytes()) for r in rows]
    # An extra before row r is at the time of row r at most: times stay in order on every topic.
    extras = [(r, tp, min(t, int(times[r])) if r < n else t, d) for r, tp, t, d in extras]
    last = 0
    fixed = []
    for r, tp, t, d in extras:
        last = max(last, t)
        fixed.append((r, tp, last, d))
    return times, payloads, fixed


def _write(path: Path, storage: str, blocks: list, *, bulk: bool, compression: str | None) -> None:
    with BagWriter(path, storage=storage, compression=compression) as w:  # type: ignore[arg-type]
        for topic, msgtype in TOPICS.items():
            w.add_topic(topic, msgtype)
        w.write_raw('/b', 0, b'\x00' * 12)  # a message written the slow way first
        for times, payloads, extras in blocks:
            if bulk:
                w.write_rows(['/a', '/b'], times, payloads, extras)
                continue
            it = iter(extras)
            nxt = next(it, None)
            for i in range(len(times) + 1):
                while nxt is not None and nxt[0] == i:
                    w.write_raw(nxt[1], nxt[2], nxt[3])
                    nxt = next(it, None)
                if i < len(times):
                    w.write_raw('/a', int(times[i]), payloads[0][i].tobytes())
                    w.write_raw('/b', int(times[i]), payloads[1][i].tobytes())


def _blocks() -> list:
    out = []
    offset = 10**9
    for seed, n in ((1, 5000), (2, 17), (3, 40000)):  # several chunks, and a block inside one
        times, payloads, extras = _rows(n, seed)
        out.append((times + offset, payloads, [(r, tp, t + offset, d) for r, tp, t, d in extras]))
        offset += 2 * 10**9
    return out


@pytest.mark.parametrize('compression', [None, 'zstd', 'lz4'])
def test_write_rows_is_write_raw_byte_for_byte(tmp_path: Path, compression: str | None) -> None:
    """Several blocks across many 1-MiB chunks: the .mcap file and metadata.yaml are identical."""
    blocks = _blocks()
    _write(tmp_path / 'slow' / 'bag', 'mcap', blocks, bulk=False, compression=compression)
    _write(tmp_path / 'fast' / 'bag', 'mcap', blocks, bulk=True, compression=compression)
    slow = (tmp_path / 'slow' / 'bag' / 'bag.mcap').read_bytes()
    fast = (tmp_path / 'fast' / 'bag' / 'bag.mcap').read_bytes()
    assert len(slow) > 5 * 2**20 or compression  # many chunks uncompressed
    assert fast == slow
    meta = [(tmp_path / b / 'bag' / 'metadata.yaml').read_text() for b in ('slow', 'fast')]
    assert meta[0] == meta[1]
    with (tmp_path / 'fast' / 'bag' / 'bag.mcap').open('rb') as f:
        summary = make_reader(f).get_summary()
        f.seek(0)
        read_by_mcap = sum(1 for _ in make_reader(f).iter_messages())
    assert summary is not None
    assert {c.compression for c in summary.chunk_indexes} == {compression or ''}
    assert len(summary.chunk_indexes) > 5
    got = list(read_raw(tmp_path / 'fast' / 'bag'))  # rosbags' reader
    assert len(got) == read_by_mcap == 1 + sum(len(t) * 2 + len(e) for t, _, e in blocks)


def test_write_rows_on_sqlite3_is_write_raw(tmp_path: Path) -> None:
    """sqlite3 takes the rows message by message: the same messages in the same order."""
    blocks = _blocks()[:2]
    _write(tmp_path / 'slow', 'sqlite3', blocks, bulk=False, compression=None)
    _write(tmp_path / 'fast', 'sqlite3', blocks, bulk=True, compression=None)
    assert list(read_raw(tmp_path / 'fast')) == list(read_raw(tmp_path / 'slow'))


def test_write_rows_refuses_times_out_of_order(tmp_path: Path) -> None:
    """A row earlier than the last message on its topic is refused, naming the topic."""
    with BagWriter(tmp_path / 'bag') as w:
        w.add_topic('/b', TOPICS['/b'])
        w.write_raw('/b', 100, b'\x00' * 12)
        with pytest.raises(BagError, match="topic '/b': log times out of order"):
            w.write_rows(['/b'], np.array([50, 200]), [np.zeros((2, 12), dtype=np.uint8)])


def test_unknown_compression_is_refused(tmp_path: Path) -> None:
    """Only zstd and lz4 chunks, and only in MCAP."""
    with pytest.raises(BagError, match="unknown compression 'gzip'"):
        BagWriter(tmp_path / 'x', compression='gzip')  # type: ignore[arg-type]
    with pytest.raises(BagError, match='compression needs mcap storage'):
        BagWriter(tmp_path / 'y', storage='sqlite3', compression='lz4')
