"""robot_description over DDS: the node's URDF, latched, again on a kinematic change; /tf without the crane."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from urdf_parser_py.urdf import URDF

from crane_wind_sim.bag import read_messages
from crane_wind_sim.core import JOINT_NAMES
from crane_wind_sim.messages import interface
from crane_wind_sim.stamps import stamp_ns

from ..urdf_kinematics import forward
from .support import ROOT, Process, probing, ros_args

T = interface.TYPESTORE.types
STARTUP_S = 60.0
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""robot_state_publisher's and the controller manager's subscription to robot_description."""


def _stamp(msg: object) -> int:
    return stamp_ns(msg.header.stamp)  # type: ignore[attr-defined]


def limits(text: str) -> dict[str, tuple[float, float]]:
    """Return joint name -> (lower, upper) of a URDF's limited joints (urdf_parser_py)."""
    robot = URDF.from_xml_string(text.encode())
    return {j.name: (j.limit.lower, j.limit.upper) for j in robot.joints if j.limit is not None and j.type != 'continuous'}


def test_the_urdf_is_latched_sent_again_on_a_limit_change_and_tf_can_leave_the_crane_out(
    tmp_path: Path, ros_domain_id: int, msgs_env: dict[str, str],
) -> None:
    """A subscriber that comes after the node's start gets the URDF (transient local); a new luff limit
    sends one with it; with publish_boom_tip_tf false /tf carries the load alone, so that a
    robot_state_publisher fed with this URDF gives the crane's frames and no frame has two parents."""
    node = Process(ros_args({'publish_boom_tip_tf': False, 'boom_tip_frame_id': 'crane/boom_tip'}), env=msgs_env)
    try:
        with probing(ros_domain_id) as h:
            pose = h.listen('/load/pose', 'geometry_msgs/msg/PoseStamped', timeout=STARTUP_S)
            h.wait_for(lambda: len(pose) >= 5, timeout=STARTUP_S, what='the node to tick')
            described = h.listen('/robot_description', 'std_msgs/msg/String', LATCHED)
            h.wait_for(lambda: len(described) >= 1, what='the latched URDF')
            first = described.messages[0].data
            assert limits(first)['luff'] == (0.0, 1.4)
            assert 'crane/turret' in first

            # The URDF received gives the node's own boom tip at the joint states of its ticks.
            states = h.listen('/joint_states', 'sensor_msgs/msg/JointState')
            tips = h.listen('/crane/boom_tip', 'geometry_msgs/msg/PointStamped')
            h.publish('/joint_commands', T['sensor_msgs/msg/JointState'](
                header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
                name=list(JOINT_NAMES), position=np.full(4, math.nan), velocity=np.array([0.3, 0.2, 0.05, 0.3]),
                effort=np.zeros(0)))
            h.wait_for(lambda: len(states) >= 60 and len(tips) >= 60, what='60 ticks of joint states and tips')
            robot = URDF.from_xml_string(first.encode())
            joints = {_stamp(m): dict(zip(m.name, m.position)) for m in states.messages}
            compared = 0
            for tip in h.received['/crane/boom_tip'].messages:
                q = joints.get(_stamp(tip))
                if q is None:
                    continue
                pos, _ = forward(robot, 'crane/boom_tip', q)
                np.testing.assert_allclose(pos, (tip.point.x, tip.point.y, tip.point.z), rtol=0.0, atol=1e-9)
                compared += 1
            assert compared >= 50
            moved = [q['slew'] for q in joints.values()]
            assert max(moved) - min(moved) > 0.01  # along a motion of every joint, not one state

            # /tf through a recorder that has tf2_msgs (this process has not, as a pip install).
            bag = tmp_path / 'tf'
            recorder = subprocess.Popen(
                [sys.executable, '-m', 'crane_wind_sim', 'record', '/tf', '-o', str(bag)], cwd=ROOT,
                env={**os.environ, **msgs_env}, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                stderr=subprocess.PIPE, text=True,
            )
            try:
                h.wait_for(lambda: h.probe.count_subscribers('/tf') > 0, timeout=30.0, what='the recorder on /tf')
                seen = len(pose)
                h.wait_for(lambda: len(pose) >= seen + 50, what='0.5 s of recording')
                recorder.send_signal(signal.SIGINT)
                _, err = recorder.communicate(timeout=20.0)
            finally:
                if recorder.poll() is None:
                    recorder.kill()
                    recorder.communicate()
            assert recorder.returncode == 0, err
            tf = [m.msg for m in read_messages(bag)]
            assert len(tf) >= 10
            for msg in tf:
                assert [(t.header.frame_id, t.child_frame_id) for t in msg.transforms] == [('world', 'load')]

            request = SetParameters.Request(parameters=[Parameter('joints.luff.max', value=1.2).to_parameter_msg()])
            response = h.call(SetParameters, '/crane_wind_sim/set_parameters', request)
            assert all(r.successful for r in response.results), response
            h.wait_for(lambda: len(described) >= 2, what='the URDF after the change')
            second = described.messages[-1].data
            assert limits(second)['luff'] == (0.0, 1.2)
            assert limits(second)['boom_tip_level'] == (-1.2, -0.0)

            request = SetParameters.Request(parameters=[Parameter('wind.timeout', value=2.0).to_parameter_msg()])
            assert all(r.successful for r in h.call(SetParameters, '/crane_wind_sim/set_parameters', request).results)
            n = len(pose)
            h.wait_for(lambda: len(pose) >= n + 20, what='ticks after a change that is not kinematic')
            assert len(described) == 2
    finally:
        code, _, err = node.stop()
    assert code == 0, err
