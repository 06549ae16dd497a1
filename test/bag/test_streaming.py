"""Tests for the streamed BagWriter (flush, snapshots, lock), compression and bag recovery."""

from __future__ import annotations

import re
import struct
import subprocess
import sys
import textwrap
from typing import TYPE_CHECKING, Any

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from crane_wind_sim.bag import STATE_KEY, BagError, BagWriter, bag_info, qos_profile, read_custom_data, read_messages
from crane_wind_sim.bag.qos import parse_qos
from crane_wind_sim.bag.recover import recover
from crane_wind_sim.bag.writer import is_being_written

from .support import msg

if TYPE_CHECKING:
    from pathlib import Path

    from crane_wind_sim.bag import Storage

FLOAT64 = 'std_msgs/msg/Float64'


def snapshot(bag: Path) -> dict[str, Any]:
    """Return the rosbag2_bagfile_information of a bag's metadata.yaml."""
    return dict(yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information'])


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_streamed_writer_snapshots_at_open_and_flush(tmp_path: Path, storage: Storage) -> None:
    """Streamed: the bag is at its final path from open on; each flush rewrites the snapshot."""
    bag = tmp_path / 'rec'
    writer = BagWriter(bag, storage=storage, atomic=False, custom_data={'a': 'b'})
    writer.open()
    assert sorted(x.name for x in tmp_path.iterdir()) == ['rec']
    assert snapshot(bag)['custom_data'] == {'a': 'b', STATE_KEY: 'recording'}
    assert is_being_written(bag)
    writer.add_topic('/wind/speed', FLOAT64)
    for i in range(5):
        writer.write('/wind/speed', 10 + i, msg(FLOAT64, data=float(i)))
    writer.set_custom_data('late', 'value')
    writer.flush()
    snap = snapshot(bag)
    assert (snap['message_count'], snap['starting_time']['nanoseconds_since_epoch']) == (5, 10)
    assert snap['topics_with_message_count'][0]['message_count'] == 5
    assert snap['custom_data']['late'] == 'value'
    with pytest.raises(BagError, match=rf'{re.escape(str(bag))}: still being recorded'):
        read_messages(bag)
    writer.close()
    assert not is_being_written(bag)
    assert read_custom_data(bag) == {'a': 'b', 'late': 'value'}
    assert [m.msg.data for m in read_messages(bag)] == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_streamed_writer_closes_on_exception_and_abort_removes(tmp_path: Path) -> None:
    """An exception in the with block closes a streamed bag complete; abort() removes it."""
    bag = tmp_path / 'rec'
    with pytest.raises(RuntimeError, match='boom'), BagWriter(bag, atomic=False) as writer:
        writer.add_topic('/wind/speed', FLOAT64)
        writer.write('/wind/speed', 1, msg(FLOAT64, data=1.0))
        raise RuntimeError('boom')
    assert [m.msg.data for m in read_messages(bag)] == [1.0]
    other = BagWriter(tmp_path / 'other', atomic=False)
    other.open()
    other.abort()
    assert sorted(x.name for x in tmp_path.iterdir()) == ['rec']


KILLED = textwrap.dedent("""
    import os, sys
    from crane_wind_sim.bag import BagWriter, jazzy_typestore
    Float64 = jazzy_typestore().types['std_msgs/msg/Float64']
    writer = BagWriter(sys.argv[1], storage=sys.argv[2], atomic=False, custom_data={'kept': 'yes'})
    writer.open()
    writer.add_topic('/wind/speed', 'std_msgs/msg/Float64')
    for i in range(1000):
        writer.write('/wind/speed', i, Float64(data=float(i)))
        if i == 599:
            writer.flush()
    os._exit(0)  # killed: no close
""")


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_killed_writer_keeps_what_it_flushed(tmp_path: Path, storage: str) -> None:
    """A writer that dies after a flush leaves a refused bag; recover() keeps the flushed messages."""
    bag = tmp_path / 'rec'
    subprocess.run([sys.executable, '-c', KILLED, str(bag), storage], check=True, timeout=60)
    assert not is_being_written(bag)
    with pytest.raises(BagError, match=r'incomplete bag: its recorder was killed .*record --recover'):
        bag_info(bag)

    got = recover(bag)

    assert (got.messages, got.topics, got.last_time_ns) == (600, 1, 599)
    assert [m.msg.data for m in read_messages(bag)] == [float(i) for i in range(600)]
    custom = read_custom_data(bag)
    assert custom['kept'] == 'yes'
    assert STATE_KEY not in custom
    assert sorted(x.name for x in tmp_path.iterdir()) == ['rec']


CUT = textwrap.dedent("""
    import os, sys
    from crane_wind_sim.bag import BagWriter, jazzy_typestore
    Float64 = jazzy_typestore().types['std_msgs/msg/Float64']
    writer = BagWriter(sys.argv[1], atomic=False)
    writer.open()
    writer.add_topic('/wind/speed', 'std_msgs/msg/Float64')
    for i in range(30):
        writer.write('/wind/speed', i, Float64(data=float(i)))
        if i % 10 == 9:
            writer.flush()
    os._exit(0)
""")


def test_recover_keeps_complete_chunks_of_a_cut_file(tmp_path: Path) -> None:
    """An MCAP cut inside its last chunk's records keeps the chunks before it."""
    bag = tmp_path / 'rec'
    subprocess.run([sys.executable, '-c', CUT, str(bag)], check=True, timeout=60)
    path = bag / 'rec.mcap'
    path.write_bytes(path.read_bytes()[:-40])  # into the last chunk's message index

    got = recover(bag)

    assert got.messages in (20, 30)
    assert [m.msg.data for m in read_messages(bag)] == [float(i) for i in range(got.messages)]


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_streamed_overwrite_replaces_a_bag_at_open(tmp_path: Path, storage: Storage) -> None:
    """overwrite=True removes an existing bag when a streamed writer opens."""
    bag = tmp_path / 'rec'
    with BagWriter(bag, storage=storage) as writer:
        writer.add_topic('/old', FLOAT64)
    with BagWriter(bag, storage=storage, atomic=False, overwrite=True) as writer:
        writer.add_topic('/new', FLOAT64)
    assert [t.topic for t in bag_info(bag).topics] == ['/new']


def test_compressed_mcap_opens_everywhere(tmp_path: Path) -> None:
    """zstd chunks read back through our reader, rosbags' AnyReader and the mcap reader."""
    bag = tmp_path / 'zbag'
    with BagWriter(bag, compress=True) as writer:
        writer.add_topic('/wind/speed', FLOAT64)
        for i in range(100):
            writer.write('/wind/speed', i, msg(FLOAT64, data=float(i)))
    assert [m.msg.data for m in read_messages(bag)] == [float(i) for i in range(100)]
    with AnyReader([bag]) as reader:
        assert reader.message_count == 100
    with (bag / 'zbag.mcap').open('rb') as stream:
        reader = make_reader(stream)
        assert {c.compression for c in reader.get_summary().chunk_indexes} == {'zstd'}
        assert sum(1 for _ in reader.iter_messages()) == 100
    with pytest.raises(BagError, match="compression needs mcap storage, not 'sqlite3'"):
        BagWriter(tmp_path / 'db', storage='sqlite3', compress=True)


def test_discovered_history_is_accepted() -> None:
    """history 'unknown' with depth 0 (what discovery reports) parses; it round-trips."""
    text = qos_profile(history='unknown', depth=0, reliability='best_effort')
    (profile,) = parse_qos(text)
    assert (profile.history.name, profile.depth, profile.reliability.name) == ('UNKNOWN', 0, 'BEST_EFFORT')
    with pytest.raises(BagError, match="durability 'unknown' is not one of"):
        qos_profile(durability='unknown')


def _record(op: int, content: bytes) -> bytes:
    return struct.pack('<BQ', op, len(content)) + content


def _text(value: str) -> bytes:
    return struct.pack('<I', len(value.encode())) + value.encode()


def test_recover_takes_a_channel_record_met_again_once(tmp_path: Path) -> None:
    """MCAP allows a channel's record again (a later chunk repeats it): recovery adds the topic once
    and keeps the messages on both sides of the repeat (a disk that filled mid-chunk left one)."""
    from crane_wind_sim.bag.recover import _MCAP_MAGIC, _scan_mcap, _Topic

    schema = _record(0x03, struct.pack('<H', 1) + _text(FLOAT64) + _text('ros2msg') + _text('float64 data'))
    channel = _record(0x04, struct.pack('<HH', 1, 1) + _text('/wind/speed') + _text('cdr') + struct.pack('<I', 0))

    def message(t: int) -> bytes:
        return _record(0x05, struct.pack('<HIQQ', 1, t, t, t) + b'\x00\x01\x00\x00' + struct.pack('<d', float(t)))

    data = _MCAP_MAGIC + schema + channel + message(1) + channel + message(2)
    records = list(_scan_mcap(tmp_path / 'x.mcap', data))
    assert [r for r in records if isinstance(r, _Topic)] == [_Topic('/wind/speed', FLOAT64, '')]
    assert [r[1] for r in records if not isinstance(r, _Topic)] == [1, 2]
