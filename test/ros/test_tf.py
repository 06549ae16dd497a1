"""Tests of the node's TF over DDS: tf2_msgs built from the ROS wheels, the node and a recorder as processes."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from crane_wind_sim.bag import read_messages
from crane_wind_sim.messages import frames, interface
from crane_wind_sim.ros.tf import MISSING
from crane_wind_sim.stamps import stamp_ns

from .support import ROOT, Process, probing, ros_args, run_to_exit

T = interface.TYPESTORE.types
STARTUP_S = 60.0
"""Time allowed for the first outputs: a cold numba cache compiles the core first."""
RECORDED = ('/tf', '/tf_static', '/load/pose', '/crane/boom_tip', '/joint_states')
ROPE_M = 3.0
"""rope.length of the defaults (the paper's crane); the winch does not move here."""


def _stamp(header: object) -> int:
    return stamp_ns(header.stamp)  # type: ignore[attr-defined]


def _record(out: Path, env: dict[str, str]) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, '-m', 'crane_wind_sim', 'record', *RECORDED, '-o', str(out)],
        cwd=ROOT, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


def _run_and_record(tmp_path: Path, domain_id: int, env: dict[str, str], params: dict) -> dict[str, list]:
    """Run the node slewing in wind, record RECORDED after it has started; return topic -> messages."""
    env = {**os.environ, **env}
    node = Process(ros_args({'commands.timeout': 0.0, 'wind.timeout': 0.0, **params}), env=env)
    recorder = None
    bag = tmp_path / 'tf'
    try:
        with probing(domain_id) as h:
            pose = h.listen('/load/pose', 'geometry_msgs/msg/PoseStamped', timeout=STARTUP_S)
            h.wait_for(lambda: len(pose) >= 5, timeout=STARTUP_S, what='the node to tick')
            h.publish('/joint_commands', T['sensor_msgs/msg/JointState'](
                header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
                name=['slew'], position=np.array([math.nan]), velocity=np.array([0.3]), effort=np.zeros(0),
            ))
            h.publish('/wind/speed', T['std_msgs/msg/Float64'](data=12.0))
            # Started after the node's first tick: /tf_static reaches it only by transient local.
            recorder = _record(bag, env)
            h.wait_for(lambda: all(h.probe.count_subscribers(t) for t in RECORDED), timeout=30.0, what='the recorder')
            seen = len(pose)
            h.wait_for(lambda: len(pose) >= seen + 150, timeout=30.0, what='1.5 s of recording')
        recorder.send_signal(signal.SIGINT)
        _, err = recorder.communicate(timeout=20.0)
        assert recorder.returncode == 0, err
    finally:
        if recorder is not None and recorder.poll() is None:
            recorder.kill()
        code, _, node_err = node.stop()
    assert code == 0, node_err
    assert MISSING not in node_err
    out: dict[str, list] = {t: [] for t in RECORDED}
    for m in read_messages([bag]):
        out[m.topic].append(m.msg)
    return out


@pytest.mark.slow
@pytest.mark.parametrize('rate_hz', [0.0, 25.0], ids=['every-tick', '25Hz'])
def test_tf_matches_pose_and_boom_tip_over_dds(
    tmp_path: Path, ros_domain_id: int, msgs_env: dict[str, str], rate_hz: float
) -> None:
    """/tf carries load/pose and crane/boom_tip exactly; /tf_static the hook, 3 m of rope below the tip."""
    got = _run_and_record(tmp_path, ros_domain_id, msgs_env, {'tf_rate_hz': rate_hz})
    poses = {_stamp(m.header): m.pose for m in got['/load/pose']}
    tips = {_stamp(m.header): m.point for m in got['/crane/boom_tip']}
    slews = {_stamp(m.header): m.position[0] for m in got['/joint_states']}
    tfs = got['/tf']
    assert len(tfs) > 20
    stamps = []
    for msg in tfs:
        tip, load = msg.transforms
        t = _stamp(tip.header)
        assert _stamp(load.header) == t
        stamps.append(t)
        assert (tip.header.frame_id, tip.child_frame_id) == ('world', 'boom_tip')
        assert (load.header.frame_id, load.child_frame_id) == ('world', 'load')
        if not (t in poses and t in tips and t in slews):
            continue  # the recorder took up /tf a little before or after the other topics
        p, q = poses[t].position, poses[t].orientation
        v, r = load.transform.translation, load.transform.rotation
        assert (v.x, v.y, v.z, r.x, r.y, r.z, r.w) == (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
        v, r = tip.transform.translation, tip.transform.rotation
        assert (v.x, v.y, v.z) == (tips[t].x, tips[t].y, tips[t].z)
        np.testing.assert_allclose((r.x, r.y, r.z, r.w), frames.yaw(slews[t]), atol=1e-15)
    matched = [t for t in stamps if t in poses and t in tips and t in slews]
    assert len(matched) > 0.8 * len(stamps)
    assert max(slews.values()) > min(slews.values())  # the crane slewed while recorded
    steps = set(np.diff(stamps))
    assert steps == {10_000_000 if rate_hz == 0.0 else 40_000_000}  # every 10 ms tick, or at 25 Hz

    (static,) = got['/tf_static']
    (hook,) = static.transforms
    assert (hook.header.frame_id, hook.child_frame_id) == ('load', 'hook')
    h, r = hook.transform.translation, hook.transform.rotation
    assert (h.x, h.y, h.z) == (0.0, 0.0, 0.425)  # the top-face centre of the 0.85 m high box
    assert (r.x, r.y, r.z, r.w) == (0.0, 0.0, 0.0, 1.0)
    for t in matched[::10]:
        p, q = poses[t].position, poses[t].orientation
        at = np.array([p.x, p.y, p.z]) + Rotation.from_quat([q.x, q.y, q.z, q.w]).apply([h.x, h.y, h.z])
        rope = math.dist(at, (tips[t].x, tips[t].y, tips[t].z))
        assert abs(rope - ROPE_M) < 1e-6  # the rigid rope's constraint holds through the TF chain


@pytest.mark.slow
def test_without_tf2_msgs_the_node_says_so_once_and_publishes_no_tf(ros_domain_id: int) -> None:
    """With no tf2_msgs on the path, the node runs, logs MISSING once and offers no /tf or /tf_static."""
    node = Process(ros_args({}))
    try:
        with probing(ros_domain_id) as h:
            pose = h.listen('/load/pose', 'geometry_msgs/msg/PoseStamped', timeout=STARTUP_S)
            h.wait_for(lambda: len(pose) >= 20, timeout=STARTUP_S, what='outputs')
            assert h.probe.count_publishers('/tf') == 0
            assert h.probe.count_publishers('/tf_static') == 0
    finally:
        code, _, err = node.stop()
    assert code == 0, err
    assert err.count(MISSING) == 1, err


@pytest.mark.slow
def test_publish_tf_false_turns_tf_off(ros_domain_id: int, msgs_env: dict[str, str]) -> None:
    """publish_tf:=false with tf2_msgs installed: no /tf or /tf_static publisher, and no complaint."""
    node = Process(ros_args({'publish_tf': False}), env=msgs_env)
    try:
        with probing(ros_domain_id) as h:
            pose = h.listen('/load/pose', 'geometry_msgs/msg/PoseStamped', timeout=STARTUP_S)
            h.wait_for(lambda: len(pose) >= 20, timeout=STARTUP_S, what='outputs')
            assert h.probe.count_publishers('/tf') == 0
            assert h.probe.count_publishers('/tf_static') == 0
    finally:
        code, _, err = node.stop()
    assert code == 0, err
    assert MISSING not in err


def test_bad_tf_frame_id_ends_the_executable_with_one_line() -> None:
    """A TF frame id that tf2 would refuse ends the node at start, naming the parameter (exit 2)."""
    result = run_to_exit(ros_args({'hook_frame_id': '/hook'}))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "crane_sim: error: parameter 'hook_frame_id' must be a TF frame id (not empty, no leading /), got '/hook'"
    ]
