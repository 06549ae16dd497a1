"""Tests for crane_wind_sim.bag.record and ``crane-wind-sim record`` (over real DDS)."""

from __future__ import annotations

import re
import signal
import threading
import time
from typing import TYPE_CHECKING, Any

import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from crane_wind_sim.app.cli import main
from crane_wind_sim.bag import STATE_KEY, BagError, jazzy_typestore, read_custom_data, read_messages
from crane_wind_sim.bag.keys import LOG_TIME_KEY, PARAMS_KEY, RECOVERED_KEY, SOURCE_KEY
from crane_wind_sim.bag.record import RecordOptions, default_topics, record
from crane_wind_sim.bag.writer import BagWriter
from crane_wind_sim.testing import Probe

from .ros_support import Command, in_thread
from .support import snapshot_count

if TYPE_CHECKING:
    from pathlib import Path

    from crane_wind_sim.bag import Storage

T = jazzy_typestore().types
SENSOR = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
INFINITE = {'sec': 9223372036, 'nsec': 854775807}


def metadata_topics(bag: Path) -> dict[str, Any]:
    """Return topic name -> topic_metadata of a bag's metadata.yaml."""
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {x['topic_metadata']['name']: x['topic_metadata'] for x in info['topics_with_message_count']}


def read_custom_data_snapshot(bag: Path) -> str:
    """Return the recorded parameter text of a recording's metadata snapshot ('' if none yet)."""
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        return str(info['custom_data'].get(PARAMS_KEY, ''))
    except (OSError, TypeError, KeyError, AttributeError, yaml.YAMLError):
        return ''


def test_default_topics_are_the_node_interface() -> None:
    """By default the node's inputs, outputs and applied inputs are recorded, with /clock and /diagnostics."""
    topics = default_topics(namespace='/crane1')
    assert '/crane1/wind/speed' in topics
    assert '/crane1/crane_wind_sim/commands' in topics
    assert '/crane1/load/pose' in topics
    assert {'/crane1/crane_wind_sim/applied/joint_commands', '/crane1/crane_wind_sim/applied/wind',
            '/crane1/crane_wind_sim/applied/parameters'} <= set(topics)
    assert topics[-2:] == ['/clock', '/diagnostics']
    assert {'/crane1/base/acceleration', '/crane1/crane_wind_sim/applied/base_acceleration',
            '/crane1/crane/outrigger_reactions', '/crane1/crane/tipping_margin',
            '/crane1/hook/pose', '/crane1/sling/tension'} <= set(topics)
    # 5 inputs, 9 outputs, the 2 of the outrigger feature (stability.enabled) and the 2 of the hook
    # block (hook.mass > 0), 4 applied streams and /clock, /diagnostics: the optional features' topics
    # are listed, recorded once they are published.
    assert len(topics) == len(set(topics)) == 24


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_records_types_qos_and_parameters(tmp_path: Path, storage: Storage) -> None:
    """The bag has the published topics with Jazzy types and hashes, the offered QoS, the parameters."""
    bag = tmp_path / 'rec'
    with Probe() as p:
        sim = Node('crane_wind_sim', context=p.context, parameter_overrides=[
            Parameter('rate_hz', value=50.0), Parameter('load.mass', value=2.5),
        ], automatically_declare_parameters_from_overrides=True)
        sim.declare_parameter('load.hook_offset', Parameter.Type.DOUBLE_ARRAY)  # declared, unset
        p.executor.add_node(sim)
        speed = p.probe.create_publisher(Float64, '/wind/speed', SENSOR)
        pose = p.probe.create_publisher(PoseStamped, '/load/pose', LATCHED)
        other = p.probe.create_publisher(Float64, '/not/recorded', 10)
        options = RecordOptions(out=bag, storage=storage, flush_interval_s=0.2)
        with in_thread(lambda stop: record(options, stop=stop, log=lambda _: None)) as out:
            p.wait_for(lambda: speed.get_subscription_count() and pose.get_subscription_count(),  # the writers' view
                    what='the recorder matched by the publishers')
            start = time.time_ns()
            for i in range(20):
                speed.publish(Float64(data=float(i)))
                msg = PoseStamped()
                msg.pose.position.x = float(i)
                pose.publish(msg)
                other.publish(Float64(data=-1.0))
                p.spin(0.01)
            p.wait_for(lambda: snapshot_count(bag) >= 40, what='a flush of 40 messages')
            hashes = {t: str(p.probe.get_publishers_info_by_topic(t)[0].topic_type_hash)
                      for t in ('/wind/speed', '/load/pose')}
            p.wait_for(lambda: '/**/crane_wind_sim' in read_custom_data_snapshot(bag), what='the parameters')
        p.executor.remove_node(sim)
        sim.destroy_node()
    summary = out['result']
    assert summary.counts == {'/wind/speed': 20, '/load/pose': 20}
    assert summary.parameters

    got = list(read_messages(bag))
    assert [m.msg.data for m in got if m.topic == '/wind/speed'] == [float(i) for i in range(20)]
    assert [m.msg.pose.position.x for m in got if m.topic == '/load/pose'] == [float(i) for i in range(20)]
    assert all(start <= m.time_ns <= time.time_ns() for m in got)
    meta = metadata_topics(bag)
    assert set(meta) == {'/wind/speed', '/load/pose'}
    store = jazzy_typestore()
    for topic, msgtype in (('/wind/speed', 'std_msgs/msg/Float64'), ('/load/pose', 'geometry_msgs/msg/PoseStamped')):
        assert meta[topic]['type'] == msgtype
        assert meta[topic]['type_description_hash'] == hashes[topic] == store.hash_rihs01(msgtype)
    (offered,) = meta['/wind/speed']['offered_qos_profiles']
    assert offered == {
        'history': 'unknown', 'depth': 0, 'reliability': 'best_effort', 'durability': 'volatile',
        'deadline': INFINITE, 'lifespan': INFINITE, 'liveliness': 'automatic',
        'liveliness_lease_duration': INFINITE, 'avoid_ros_namespace_conventions': False,
    }
    (offered,) = meta['/load/pose']['offered_qos_profiles']
    assert (offered['reliability'], offered['durability']) == ('reliable', 'transient_local')

    custom = read_custom_data(bag)
    assert STATE_KEY not in custom
    assert (custom[SOURCE_KEY], custom[LOG_TIME_KEY]) == ('record', 'receive')
    params = yaml.safe_load(custom[PARAMS_KEY])['/**/crane_wind_sim']['ros__parameters']
    assert params == {'rate_hz': 50.0, 'load.mass': 2.5}

    with AnyReader([bag]) as reader:
        assert sum(1 for _ in reader.messages()) == 40
    if storage == 'mcap':
        with (bag / 'rec.mcap').open('rb') as stream:
            assert sum(1 for _ in make_reader(stream).iter_messages()) == 40


def test_use_sim_time_logs_the_last_clock(tmp_path: Path) -> None:
    """With use_sim_time, each message is logged at the sim time of the last /clock received."""
    bag = tmp_path / 'rec'
    with Probe() as p:
        clock = p.probe.create_publisher(Clock, '/clock', QoSProfile(depth=1))
        speed = p.probe.create_publisher(Float64, '/wind/speed', 10)
        options = RecordOptions(out=bag, topics=('/wind/speed',), use_sim_time=True, flush_interval_s=0.2)
        with in_thread(lambda stop: record(options, stop=stop, log=lambda _: None)):
            tick = 0

            def publish_clock() -> None:
                nonlocal tick
                tick += 1
                msg = Clock()
                msg.clock.sec, msg.clock.nanosec = 100 + tick // 100, (tick % 100) * 10_000_000
                clock.publish(msg)

            p.wait_for(lambda: (publish_clock(), speed.get_subscription_count())[1] > 0,
                    what='the recorder matched by the /wind/speed publisher')
            for _ in range(3):
                publish_clock()
            time.sleep(0.2)  # let the recorder take the clock before the data (best effort)
            for i in range(10):
                speed.publish(Float64(data=float(i)))
                p.spin(0.02)
            p.wait_for(lambda: snapshot_count(bag) >= 10, what='a flush of 10 messages')
            last = 100 * 10**9 + tick * 10_000_000
    times = [m.time_ns for m in read_messages(bag)]
    assert len(times) == 10
    assert all(100 * 10**9 < t <= last for t in times)
    assert read_custom_data(bag)[LOG_TIME_KEY] == 'sim'


def test_use_sim_time_without_clock_fails_and_leaves_nothing(tmp_path: Path) -> None:
    """No /clock within clock_wait_s is an error naming --use-sim-time; no empty bag stays."""
    options = RecordOptions(out=tmp_path / 'rec', use_sim_time=True, clock_wait_s=0.3)
    with pytest.raises(BagError, match=r'no /clock within 0\.3 s: --use-sim-time needs'):
        record(options, log=lambda _: None)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=['SIGINT', 'SIGTERM', 'SIGHUP'])
def test_signal_closes_the_bag_complete(tmp_path: Path, sig: int) -> None:
    """Ctrl-C, SIGTERM and SIGHUP end the recorder with exit 0 and a complete bag of every message."""
    bag = tmp_path / 'rec'
    recorder = Command(['record', '-o', str(bag), '--flush-interval', '0.2', '/wind/speed'])
    try:
        with Probe() as p:
            speed = p.probe.create_publisher(Float64, '/wind/speed', 100)  # depth: none overwritten unsent
            p.wait_for(lambda: speed.get_subscription_count() > 0, what='the recorder matched by the publisher')
            for i in range(30):
                speed.publish(Float64(data=float(i)))
                p.spin(0.005)
            p.wait_for(lambda: snapshot_count(bag) == 30, what='a flush of 30 messages')
    finally:
        code, _, err = recorder.stop(sig)
    assert code == 0, err
    assert 'Traceback' not in err
    assert STATE_KEY not in read_custom_data(bag)
    assert [m.msg.data for m in read_messages(bag)] == [float(i) for i in range(30)]


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_sigkill_loses_at_most_the_last_flush_interval(tmp_path: Path, storage: str) -> None:
    """A killed recording is refused with the remedy; --recover keeps all but the last flush interval."""
    bag = tmp_path / 'rec'
    flush = 0.5
    recorder = Command(['record', '-o', str(bag), '-s', storage, '--flush-interval', str(flush), '/wind/speed'])
    sent = 0
    try:
        with Probe() as p:
            speed = p.probe.create_publisher(Float64, '/wind/speed', 100)
            p.wait_for(lambda: speed.get_subscription_count() > 0, what='the recorder matched by the publisher')
            end = time.monotonic() + 2.5
            while time.monotonic() < end:
                speed.publish(Float64(data=float(sent)))
                sent += 1
                p.spin(0.01)
            killed_ns = time.time_ns()
            recorder.kill()
    finally:
        if recorder.popen.poll() is None:
            recorder.kill()
    flushed = snapshot_count(bag)
    assert flushed > 0
    with pytest.raises(BagError, match=rf'{re.escape(str(bag))}: incomplete bag: .*crane-wind-sim record --recover'):
        read_messages(bag)

    assert main(['record', '--recover', str(bag)]) == 0

    got = list(read_messages(bag))
    values = [m.msg.data for m in got]
    assert values == [float(values[0] + i) for i in range(len(values))]  # nothing lost in between
    assert len(values) >= flushed
    assert killed_ns - got[-1].time_ns <= (flush + 1.0) * 1e9  # the bound, with slack for a busy CI
    assert read_custom_data(bag)[RECOVERED_KEY].startswith(f'{len(values)} messages saved')


def test_recover_refuses_what_is_not_a_killed_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--recover on a complete bag or on a non-bag is a one-line error, exit 2."""
    from .support import write_bag

    complete = tmp_path / 'complete'
    write_bag(complete)
    assert main(['record', '--recover', str(complete)]) == 2
    assert main(['record', '--recover', str(tmp_path / 'nothing')]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [
        f'crane-wind-sim: error: {complete}: complete bag (closed by its writer), nothing to recover',
        f'crane-wind-sim: error: {tmp_path / "nothing"}: not a bag directory with metadata.yaml, nothing to recover',
    ]


def test_existing_output_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Recording onto an existing path is a one-line error before anything is subscribed."""
    (tmp_path / 'rec').mkdir()
    (tmp_path / 'rec' / 'keep.txt').write_text('x')
    assert main(['record', '-o', str(tmp_path / 'rec'), '--duration', '0.1']) == 2
    err = capsys.readouterr().err
    assert err.strip() == f'crane-wind-sim: error: {tmp_path / "rec"}: exists already (--overwrite replaces a bag)'
    assert (tmp_path / 'rec' / 'keep.txt').exists()


def test_a_stalled_recorder_stopped_behind_loses_no_message(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A recorder whose writing stalls (a slow disk, a starved process), stopped while it is behind,
    still records every message DDS had received for it.

    The first write blocks for 5 s while 600 poses and 600 wind speeds arrive: its reader history
    holds them (a keep-last 100 history dropped the oldest), and the stop, which comes during the
    stall once every message is acknowledged, writes all that waits on both topics before closing.
    """
    bag = tmp_path / 'rec'
    stalled = threading.Event()
    write_raw = BagWriter.write_raw

    def slow_write(self: BagWriter, topic: str, time_ns: int, data: bytes) -> None:
        if not stalled.is_set():
            stalled.set()
            time.sleep(5.0)
        write_raw(self, topic, time_ns, data)

    monkeypatch.setattr(BagWriter, 'write_raw', slow_write)
    n = 600
    with Probe() as p:
        pose = p.probe.create_publisher(PoseStamped, '/load/pose', 10)  # the node's output QoS
        speed = p.probe.create_publisher(Float64, '/wind/speed', 10)
        options = RecordOptions(out=bag, topics=('/load/pose', '/wind/speed'), flush_interval_s=0.2)
        with in_thread(lambda stop: record(options, stop=stop, log=lambda _: None)) as out:
            p.wait_for(lambda: pose.get_subscription_count() > 0 and speed.get_subscription_count() > 0,
                    what='the recorder matched by the publishers')
            for i in range(n):
                msg = PoseStamped()
                msg.pose.position.x = float(i)
                pose.publish(msg)
                speed.publish(Float64(data=float(i)))
                p.spin(0.005)  # 200 Hz: the node's pace or faster, within what depth 10 delivers
            for publisher in (pose, speed):
                assert publisher.wait_for_all_acked(Duration(seconds=20)), 'not acknowledged by the recorder'
            assert stalled.is_set()
            assert snapshot_count(bag) < 2 * n  # it is behind when stopped
    assert out['result'].counts == {'/load/pose': n, '/wind/speed': n}
    got = list(read_messages(bag))
    assert [m.msg.pose.position.x for m in got if m.topic == '/load/pose'] == [float(i) for i in range(n)]
    assert [m.msg.data for m in got if m.topic == '/wind/speed'] == [float(i) for i in range(n)]
