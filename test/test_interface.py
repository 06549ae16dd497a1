"""Tests of the message conversions (no DDS)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from crane_wind_sim.core import JOINT_NAMES, InputError, SimParams, Simulation
from crane_wind_sim.core.rotation import quat_to_matrix
from crane_wind_sim.messages.cdr import output_messages
from crane_wind_sim.messages.interface import (
    INPUTS,
    OUTPUTS,
    TYPESTORE,
    apply_input,
    command_interfaces,
    deserialize,
    input_key,
    resolve,
    serialize,
)
from crane_wind_sim.stamps import stamp_ns

T = TYPESTORE.types


def _moving_sim() -> Simulation:
    sim = Simulation(SimParams())
    sim.set_wind((8.0, 3.0, 0.0))
    sim.command_velocity('slew', 0.2)
    for _ in range(80):
        sim.step()
    return sim


def _joint_cmd(names, position=(), velocity=()):
    return T['sensor_msgs/msg/JointState'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
        name=list(names), position=np.array(position, dtype=float),
        velocity=np.array(velocity, dtype=float), effort=np.zeros(0),
    )


def test_resolve_names() -> None:
    """Relative names resolve in the namespace, private ones under the node."""
    assert resolve('wind/speed') == '/wind/speed'
    assert resolve('~/commands') == '/crane_wind_sim/commands'
    assert resolve('load/pose', namespace='/crane1') == '/crane1/load/pose'
    assert resolve('~/commands', namespace='/crane1') == '/crane1/crane_wind_sim/commands'
    assert input_key('/crane_wind_sim/commands') == 'commands'
    assert input_key('/load/pose') is None


def test_output_messages_show_the_snapshot() -> None:
    """Every output message carries the snapshot's values, stamps and frames."""
    sim = _moving_sim()
    snap = sim.snapshot()
    msgs = output_messages(snap, frame_id='world', load_frame_id='load')
    assert set(msgs) == set(OUTPUTS)
    pose = msgs['pose']
    assert pose.header.frame_id == 'world'
    assert stamp_ns(pose.header.stamp) == snap.time_ns
    assert (pose.pose.position.x, pose.pose.position.y, pose.pose.position.z) == snap.position
    q = pose.pose.orientation
    assert (q.w, q.x, q.y, q.z) == snap.orientation
    odom = msgs['odom']
    assert odom.child_frame_id == 'load'
    r = np.array(quat_to_matrix(snap.orientation))
    lin = odom.twist.twist.linear
    np.testing.assert_allclose(r @ [lin.x, lin.y, lin.z], snap.velocity, atol=1e-12)
    ang = odom.twist.twist.angular
    assert (ang.x, ang.y, ang.z) == snap.angular_velocity
    js = msgs['joint_states']
    assert list(js.name) == ['slew', 'telescope', 'luff', 'winch']
    np.testing.assert_array_equal(js.position, snap.joint_positions)
    assert js.effort[3] == snap.tension
    f = msgs['tension'].wrench.force
    assert math.isclose(math.sqrt(f.x**2 + f.y**2 + f.z**2), snap.tension, rel_tol=1e-12)
    assert msgs['effective_area'].data == snap.effective_area > 0.0
    w = msgs['wind_force'].wrench.force
    assert (w.x, w.y, w.z) == snap.wind_force


def test_cdr_round_trip() -> None:
    """Every output message survives serialisation to CDR and back."""
    msgs = output_messages(_moving_sim().snapshot())
    for key, msg in msgs.items():
        back = deserialize(serialize(msg), OUTPUTS[key].msgtype)
        assert serialize(back) == serialize(msg)


def test_malformed_cdr_refused() -> None:
    """Truncated CDR is an InputError naming the type."""
    data = serialize(output_messages(_moving_sim().snapshot())['pose'])
    with pytest.raises(InputError, match=r'malformed geometry_msgs/msg/PoseStamped message'):
        deserialize(data[:20], 'geometry_msgs/msg/PoseStamped')


def test_wind_inputs() -> None:
    """A wind speed blows along wind.direction; a wind vector in another frame is refused."""
    sim = Simulation(SimParams())
    apply_input(sim, 'wind_speed', T['std_msgs/msg/Float64'](data=7.0))
    assert sim.step().wind == (7.0, 0.0, 0.0)
    vec = T['geometry_msgs/msg/Vector3Stamped'](
        header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id='map'),
        vector=T['geometry_msgs/msg/Vector3'](x=1.0, y=2.0, z=0.0),
    )
    with pytest.raises(InputError, match=r"wind velocity in frame 'map'; expected 'world'"):
        apply_input(sim, 'wind_velocity', vec)
    with pytest.raises(InputError, match=r'wind speed must not be negative'):
        apply_input(sim, 'wind_speed', T['std_msgs/msg/Float64'](data=-1.0))


@pytest.mark.parametrize(
    ('names', 'pos', 'vel', 'match'),
    [
        (['boom'], [], [0.1], r"unknown joint\(s\) \['boom'\]"),
        (['slew', 'luff'], [], [0.1], r'2 names but 0 position and 1 velocity entries, neither one per name nor packed'),
        (['slew'], [1.0], [0.1], r'slew has both a position and a velocity'),
        (['slew'], [math.nan], [math.nan], r'joint_commands slew: neither a finite position nor a finite velocity'),
        (['winch'], [], [math.inf], r'winch is infinite'),
        ([], [], [], r'names no joint'),
        (['slew', 'slew'], [], [0.1, 0.2], r'names a joint twice'),
    ],
)
def test_bad_joint_commands_refused(names, pos, vel, match) -> None:
    """Bad joint commands are refused whole, naming the problem; nothing is applied."""
    sim = Simulation(SimParams())
    with pytest.raises(InputError, match=match):
        apply_input(sim, 'joint_commands', _joint_cmd(names, pos, vel))
    assert sim.input_status().command_modes == ('hold',) * 4


def test_joint_commands_and_clamping() -> None:
    """Velocity entries command velocity, position entries targets; beyond limits is clamped and said."""
    sim = Simulation(SimParams())
    warnings = apply_input(sim, 'joint_commands', _joint_cmd(['slew', 'luff'], [math.nan, 2.0], [0.5, math.nan]))
    assert sim.input_status().command_modes == ('velocity', 'hold', 'position', 'hold')
    assert warnings == ['slew velocity command 0.5 clamped to 0.3', 'luff position command 2 clamped to 1.4']


def test_packed_joint_commands_are_read_by_the_declared_interfaces() -> None:
    """As JointStateTopicSystem writes them: every name, each array packed in name order with the
    commands of the joints that declare that interface (here the winch by position)."""
    declared = command_interfaces({'joints.winch.command_interface': 'position'})
    assert declared == {'slew': 'velocity', 'telescope': 'velocity', 'luff': 'velocity', 'winch': 'position'}
    sim = Simulation(SimParams())
    apply_input(sim, 'joint_commands', _joint_cmd(list(JOINT_NAMES), [3.5], [0.1, 0.05, -0.02]),
                joint_interfaces=declared)
    assert sim.input_status().command_modes == ('velocity', 'velocity', 'velocity', 'position')
    assert sim.applied().velocity[:3] == (0.1, 0.05, -0.02)
    assert sim.applied().position[3] == 3.5

    # A subset of the joints, in another order.
    sim = Simulation(SimParams())
    apply_input(sim, 'joint_commands', _joint_cmd(['winch', 'luff'], [2.5], [0.03]), joint_interfaces=declared)
    assert sim.input_status().command_modes == ('hold', 'hold', 'velocity', 'position')
    assert (sim.applied().velocity[2], sim.applied().position[3]) == (0.03, 2.5)

    # Counts that fit neither reading name the parameter to set; nothing is applied.
    sim = Simulation(SimParams())
    with pytest.raises(InputError, match=r'4 names but 1 position and 3 velocity entries.*'
                                         r'\(slew velocity, telescope velocity, luff velocity, winch velocity\).*'
                                         r'set joints.<name>.command_interface'):
        apply_input(sim, 'joint_commands', _joint_cmd(list(JOINT_NAMES), [3.5], [0.1, 0.05, -0.02]),
                    joint_interfaces=command_interfaces({}))
    assert sim.input_status().command_modes == ('hold',) * 4


def test_a_joint_no_controller_claims_is_left_alone() -> None:
    """NaN in every field of a joint (ros2_control's unclaimed command) leaves it as it was; the
    other joints of the message are commanded."""
    sim = Simulation(SimParams())
    apply_input(sim, 'joint_commands', _joint_cmd(['slew', 'luff'], [], [0.1, math.nan]))
    assert sim.input_status().command_modes == ('velocity', 'hold', 'hold', 'hold')


def test_forward_commands() -> None:
    """~/commands needs one entry per joint and follows command_interface."""
    sim = Simulation(SimParams())
    arr = T['std_msgs/msg/Float64MultiArray'](
        layout=T['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0), data=np.array([0.1, 0.0, 0.0, 0.0]))
    apply_input(sim, 'commands', arr, command_interface='velocity')
    assert sim.input_status().command_modes[0] == 'velocity'
    arr.data = np.array([0.1, 0.0])
    with pytest.raises(InputError, match=r'~/commands has 2 entries, expected 4'):
        apply_input(sim, 'commands', arr)
    arr.data = np.array([0.1, math.nan, 0.0, 0.0])
    with pytest.raises(InputError, match=r'~/commands telescope velocity is not finite'):
        apply_input(sim, 'commands', arr)


def test_topic_tables() -> None:
    """The interface names the issue's topics with Jazzy message types."""
    assert {t.name for t in INPUTS.values()} == {'wind/speed', 'wind/velocity', 'joint_commands', '~/commands',
                                                 'base/acceleration'}
    for t in (*INPUTS.values(), *OUTPUTS.values()):
        assert t.msgtype in TYPESTORE.types


def test_base_acceleration_input() -> None:
    """base/acceleration holds the linear part in the world frame; another frame or an angular part is refused."""
    v3 = T['geometry_msgs/msg/Vector3']

    def accel(frame: str, wz: float) -> Any:
        header = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=frame)
        return T['geometry_msgs/msg/AccelStamped'](
            header=header, accel=T['geometry_msgs/msg/Accel'](linear=v3(x=0.5, y=0.0, z=-0.1), angular=v3(x=0.0, y=0.0, z=wz)))

    sim = Simulation(SimParams())
    apply_input(sim, 'base_acceleration', accel('', 0.0))
    assert sim.applied().base == (0.5, 0.0, -0.1)
    with pytest.raises(InputError, match=r"base acceleration in frame 'map'"):
        apply_input(sim, 'base_acceleration', accel('map', 0.0))
    with pytest.raises(InputError, match='angular part'):
        apply_input(sim, 'base_acceleration', accel('world', 0.1))
