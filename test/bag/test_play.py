"""Tests for crane_wind_sim.bag.play and ``crane-wind-sim play`` (over real DDS)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest
from rclpy.qos import ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from crane_wind_sim.bag import BagError, BagWriter, jazzy_typestore, qos_profile
from crane_wind_sim.bag.play import PlayOptions, Timeline, parse_remap, play, publisher_qos
from crane_wind_sim.stamps import stamp_ns
from crane_wind_sim.testing import Probe, Received

from .ros_support import BEST_EFFORT, in_thread

if TYPE_CHECKING:
    from pathlib import Path

T = jazzy_typestore().types
STEP_NS = 50_000_000
INF = QosTime(9223372036, 854775807)


def speed(value: float) -> Any:
    """Build a std_msgs/Float64."""
    return T['std_msgs/msg/Float64'](data=value)


def bag_of(path: Path, *, count: int = 20, start_ns: int = 10**9) -> Path:
    """Write /wind/speed (best effort) and /other (reliable) every STEP_NS from start_ns."""
    with BagWriter(path) as writer:
        writer.add_topic('/wind/speed', 'std_msgs/msg/Float64', qos=qos_profile(reliability='best_effort', depth=5))
        writer.add_topic('/other', 'std_msgs/msg/Float64')
        for i in range(count):
            writer.write('/wind/speed', start_ns + i * STEP_NS, speed(float(i)))
            writer.write('/other', start_ns + i * STEP_NS, speed(-float(i)))
    return path


def values(box: Received) -> list[float]:
    """Return the data of the Float64 messages received."""
    return [m.data for m in box.messages]


def test_publisher_qos_adapts_recorded_offers() -> None:
    """Agreeing offers are kept; mixed reliability falls back to reliable; unknown depth to 10."""
    def offer(rel: QosReliability, dur: QosDurability = QosDurability.VOLATILE,
              history: QosHistory = QosHistory.UNKNOWN, depth: int = 0) -> Qos:
        return Qos(history, depth, rel, dur, INF, INF, QosLiveliness.AUTOMATIC, INF, False)

    best = publisher_qos([offer(QosReliability.BEST_EFFORT)] * 2)
    assert (best.reliability, best.depth) == (ReliabilityPolicy.BEST_EFFORT, 10)
    mixed = publisher_qos([offer(QosReliability.BEST_EFFORT), offer(QosReliability.RELIABLE)])
    assert mixed.reliability == ReliabilityPolicy.RELIABLE
    latched = publisher_qos([offer(QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, QosHistory.KEEP_LAST, 1)])
    assert (latched.durability.name, latched.depth) == ('TRANSIENT_LOCAL', 1)


def test_timeline_rate_and_pause() -> None:
    """Bag time runs at the rate, stands still while paused and goes on from there."""
    line = Timeline(1_000, rate=2.0, paused=False, now_ns=0)
    assert line.due(1_000 + 200) == 100
    assert line.position(50) == 1_100
    line.pause(50)
    assert line.position(10_000) == 1_100
    line.resume(10_000)
    assert line.due(1_300) == 10_100


def test_parse_remap() -> None:
    """FROM:=TO gives absolute names; other forms are refused."""
    assert parse_remap('wind/speed:=/tunnel/wind') == ('/wind/speed', '/tunnel/wind')
    with pytest.raises(BagError, match='not of the form FROM:=TO'):
        parse_remap('/a=/b')
    with pytest.raises(BagError, match="invalid topic '/a b'"):
        parse_remap('/x:=/a b')


def test_plays_with_recorded_timing_rate_and_qos(tmp_path: Path) -> None:
    """Messages come in order at (t_i - t_0) / rate; a best-effort topic is offered best effort."""
    bag = bag_of(tmp_path / 'bag')
    with Probe() as p:
        got = p.listen('/wind/speed', 'std_msgs/msg/Float64', BEST_EFFORT, wait=False)
        options = PlayOptions(bag=bag, rate=2.0, start_paused=True)
        lines: list[str] = []
        with in_thread(lambda stop: play(options, stop=stop, log=lines.append)) as out:
            p.wait_for(lambda: p.probe.count_publishers('/wind/speed') > 0, what='the player')
            (info,) = p.probe.get_publishers_info_by_topic('/wind/speed')
            assert info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
            p.wait_for(lambda: '/wind/speed: matched by 1 subscription' in lines,  # best effort: none lost
                    what="the player's /wind/speed matched by the probe")
            assert p.trigger('/crane_wind_sim_player/resume').message == 'playing'
            p.wait_for(lambda: 'result' in out or len(got) == 20, what='20 messages')
            p.wait_for(lambda: 'result' in out, what='the end of playback')
    assert values(got) == [float(i) for i in range(20)]
    gaps = np.diff(got.times_ns) * 1e-9
    assert np.median(gaps) == pytest.approx(STEP_NS * 1e-9 / 2.0, abs=0.01)
    assert (got.times_ns[-1] - got.times_ns[0]) * 1e-9 == pytest.approx(19 * STEP_NS * 1e-9 / 2.0, abs=0.15)
    assert out['result'].counts == {'/wind/speed': 20, '/other': 20}


def test_topics_remap_offset_duration_and_clock(tmp_path: Path) -> None:
    """--topics, --remap, --start-offset and --playback-duration select; --clock publishes bag time."""
    bag = bag_of(tmp_path / 'bag')
    with Probe() as p:
        got = p.listen('/renamed', 'std_msgs/msg/Float64', wait=False)
        other = p.listen('/wind/speed', 'std_msgs/msg/Float64', BEST_EFFORT, wait=False)
        clock = p.listen('/clock', 'rosgraph_msgs/msg/Clock', BEST_EFFORT, wait=False)
        options = PlayOptions(
            bag=bag, topics=('/other',), remap=(('/other', '/renamed'),), start_offset_s=0.2,
            playback_duration_s=0.3, clock_hz=50.0, start_paused=True,
        )
        lines: list[str] = []
        with in_thread(lambda stop: play(options, stop=stop, log=lines.append)) as out:
            p.wait_for(lambda: '/renamed: matched by 1 subscription' in lines, what="the player's /renamed matched")
            p.wait_for(lambda: len(clock) >= 3, what='/clock while paused')
            p.trigger('/crane_wind_sim_player/resume')
            p.wait_for(lambda: 'result' in out, what='the end of playback')
            p.wait_for(lambda: len(got) >= 7, what='the 7 messages played')
    assert values(got) == [-4.0, -5.0, -6.0, -7.0, -8.0, -9.0, -10.0]
    assert other.raw == []
    stamps = [m.clock for m in clock.messages]
    ns = [stamp_ns(s) for s in stamps]
    assert ns[0] == 10**9 + 4 * STEP_NS  # paused at the start offset
    assert all(b >= a for a, b in zip(ns, ns[1:]))
    assert ns[-1] <= 10**9 + 10 * STEP_NS + STEP_NS


def test_pause_and_resume_services(tmp_path: Path) -> None:
    """~/pause holds the playback, ~/resume goes on where it stopped, ~/toggle_paused flips."""
    bag = bag_of(tmp_path / 'bag', count=40)
    with Probe() as p:
        got = p.listen('/other', 'std_msgs/msg/Float64', wait=False)
        options = PlayOptions(bag=bag, topics=('/other',), start_paused=True)
        lines: list[str] = []
        with in_thread(lambda stop: play(options, stop=stop, log=lines.append)) as out:
            p.wait_for(lambda: '/other: matched by 1 subscription' in lines, what="the player's /other matched")
            assert p.trigger('/crane_wind_sim_player/toggle_paused').message == 'playing'
            p.wait_for(lambda: len(got) >= 5, what='5 messages')
            assert p.trigger('/crane_wind_sim_player/pause').message == 'paused'
            held = len(got)
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                p.spin(0.05)
            assert len(got) <= held + 1  # at most one was on its way
            assert p.trigger('/crane_wind_sim_player/resume').success
            p.wait_for(lambda: 'result' in out, what='the end of playback')
            p.wait_for(lambda: len(got) >= 40, what='the 40 messages played')
    assert values(got) == [-float(i) for i in range(40)]


def test_loop_plays_again_until_stopped(tmp_path: Path) -> None:
    """--loop starts over at the end; stopping ends it cleanly."""
    bag = bag_of(tmp_path / 'bag', count=5)
    with Probe() as p:
        got = p.listen('/other', 'std_msgs/msg/Float64', wait=False)
        options = PlayOptions(bag=bag, topics=('/other',), loop=True, rate=5.0, start_paused=True)
        lines: list[str] = []
        with in_thread(lambda stop: play(options, stop=stop, log=lines.append)) as out:
            p.wait_for(lambda: '/other: matched by 1 subscription' in lines, what="the player's /other matched")
            p.trigger('/crane_wind_sim_player/resume')
            p.wait_for(lambda: len(got) >= 12, what='more than two passes')
    assert values(got)[:12] == [-float(i % 5) for i in range(12)]
    assert out['result'].loops >= 2
