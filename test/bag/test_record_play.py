"""record -> play -> record gives the same messages (three subprocesses over real DDS)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from crane_wind_sim.bag import read_raw
from crane_wind_sim.testing import Probe

from .ros_support import Command, matched
from .support import snapshot_count

if TYPE_CHECKING:
    from pathlib import Path

TOPICS = ('/wind/speed', '/joint_commands', '/load/pose')
QOS = {
    '/wind/speed': QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT),
    '/joint_commands': QoSProfile(depth=10),
    '/load/pose': QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL),
}
COUNT = 15


def offered(bag: Path) -> dict[str, tuple[str, str, str]]:
    """Return topic -> (type, reliability, durability) of a bag's metadata."""
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    out = {}
    for x in info['topics_with_message_count']:
        meta = x['topic_metadata']
        (qos,) = meta['offered_qos_profiles']
        out[meta['name']] = (meta['type'], qos['reliability'], qos['durability'])
    return out


@pytest.mark.slow
def test_record_play_record_gives_the_same_messages(tmp_path: Path) -> None:
    """Recording a bag's playback gives its messages byte for byte, in order, with its QoS."""
    first, second = tmp_path / 'first', tmp_path / 'second'
    recorder = Command(['record', '-o', str(first), '--flush-interval', '0.2', *TOPICS])
    try:
        with Probe() as p:
            pubs = {
                '/wind/speed': p.probe.create_publisher(Float64, '/wind/speed', QOS['/wind/speed']),
                '/joint_commands': p.probe.create_publisher(JointState, '/joint_commands', QOS['/joint_commands']),
                '/load/pose': p.probe.create_publisher(PoseStamped, '/load/pose', QOS['/load/pose']),
            }
            p.wait_for(lambda: all(pub.get_subscription_count() for pub in pubs.values()),  # the writers' view
                    what='the first recorder matched by every publisher')
            for i in range(COUNT):
                pubs['/wind/speed'].publish(Float64(data=0.5 * i))
                pubs['/joint_commands'].publish(JointState(name=['slew'], velocity=[0.01 * i]))
                pose = PoseStamped()
                pose.header.frame_id = 'world'
                pose.pose.position.z = -float(i)
                pubs['/load/pose'].publish(pose)
                end = time.monotonic() + 0.05
                while time.monotonic() < end:
                    p.spin(0.01)
            p.wait_for(lambda: snapshot_count(first) == 3 * COUNT, what='the first recording')
    finally:
        code, _, err = recorder.stop()
    assert code == 0, err

    recorder = Command(['record', '-o', str(second), '--flush-interval', '0.2', *TOPICS])
    player = Command(['play', str(first), '--start-paused'])
    try:
        with Probe() as p:
            p.wait_for(lambda: all(matched(player.stderr(), t) for t in TOPICS),
                    what="the second recorder matched by the player's publishers")
            p.trigger('/crane_wind_sim_player/resume')
            code, _, err = player.wait()
            assert code == 0, err
            p.wait_for(lambda: snapshot_count(second) == 3 * COUNT, what='the second recording')
    finally:
        player.stop()
        code, _, err = recorder.stop()
    assert code == 0, err

    a = list(read_raw(first))
    b = list(read_raw(second))
    for topic in TOPICS:
        assert [m.data for m in a if m.topic == topic] == [m.data for m in b if m.topic == topic]
    assert offered(first) == offered(second)
    assert offered(first)['/wind/speed'][1:] == ('best_effort', 'volatile')
    assert offered(first)['/load/pose'][1:] == ('reliable', 'transient_local')
    # The timing is replayed: arrival times since the first message agree to within 0.15 s (a busy
    # machine delays receptions by tens of ms; a lost timing would be off by the whole run).
    for topic in TOPICS:
        ta = np.diff([m.time_ns for m in a if m.topic == topic]) * 1e-9
        tb = np.diff([m.time_ns for m in b if m.topic == topic]) * 1e-9
        assert np.max(np.abs(np.cumsum(ta) - np.cumsum(tb))) < 0.15
