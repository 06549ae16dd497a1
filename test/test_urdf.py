"""The crane's URDF: read back by ROS's own Python URDF parser, its kinematics against the core's.

Forward kinematics are composed here from what urdf_parser_py read (each joint's origin, axis,
type and mimic), not from the generator's code: the boom tip and the rope's plumb point must be
the core's crane.boom_tip to 1e-9 m at any joint state, the tip frame level and turned by the slew.
"""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from urdf_parser_py.urdf import URDF

from crane_wind_sim import config
from crane_wind_sim.core import JOINT_NAMES, ParameterError
from crane_wind_sim.core.crane import boom_tip
from crane_wind_sim.messages.urdf import URDF_PARAMETERS, crane_urdf

from .ros.topic_system import Block
from .urdf_kinematics import forward, rotation

ROOT = Path(__file__).resolve().parents[1]

CUSTOM = {
    'crane.pivot_radius': 2.1, 'crane.pivot_height': 3.4, 'boom_tip_frame_id': 'crane/boom_tip',
    'frame_id': 'site', 'joints.slew.min': -2.5, 'joints.slew.max': 3.0, 'joints.telescope.min': 9.0,
    'joints.telescope.max': 42.0, 'joints.luff.min': -0.1, 'joints.luff.max': 1.5, 'joints.winch.max': 80.0,
    'joints.winch.max_velocity': 0.7, 'crane.initial.telescope': 10.0,
}


def parse(values: Mapping[str, Any]) -> Any:
    """Return urdf_parser_py's robot of the URDF for values."""
    return URDF.from_xml_string(crane_urdf(values).encode())


def random_states(n: int, seed: int) -> list[dict[str, float]]:
    """Return n joint states: anywhere within wide bounds (kinematics hold beyond the limits too)."""
    rng = np.random.default_rng(seed)
    return [{'slew': rng.uniform(-20.0, 20.0), 'telescope': rng.uniform(0.0, 60.0),
             'luff': rng.uniform(-1.6, 1.6), 'winch': rng.uniform(0.0, 100.0)} for _ in range(n)]


@pytest.mark.parametrize('values', [{}, CUSTOM], ids=['defaults', 'custom'])
def test_forward_kinematics_give_the_boom_tip_to_a_nanometre(values: dict[str, Any]) -> None:
    """At random joint states the URDF's boom tip is the core's to 1e-9 m, level and turned by the slew;
    the rope's plumb point is the rope length below it."""
    robot = parse(values)
    v = {**config.defaults(), **values}
    tip_link, plumb_link = v['boom_tip_frame_id'], v['boom_tip_frame_id'].rpartition('/')[0]
    plumb_link = f'{plumb_link}/rope_plumb' if plumb_link else 'rope_plumb'
    worst = 0.0
    for q in random_states(200, seed=len(values)):
        joints = [q[name] for name in JOINT_NAMES]
        want, _, _ = boom_tip(np.array(joints), np.zeros(4), np.zeros(4), v['crane.pivot_radius'], v['crane.pivot_height'])
        pos, rot = forward(robot, tip_link, q)
        worst = max(worst, float(np.max(np.abs(pos - np.array(want)))))
        np.testing.assert_allclose(rot, rotation(np.array([0.0, 0.0, 1.0]), q['slew']), atol=1e-12)
        plumb, plumb_rot = forward(robot, plumb_link, q)
        np.testing.assert_allclose(plumb, np.array(want) - (0.0, 0.0, q['winch']), rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(plumb_rot, rot, atol=1e-12)
    assert worst <= 1e-9, worst


def test_a_tree_from_frame_id_with_the_node_joint_names_and_limits() -> None:
    """One root (frame_id), every link one parent; the four crane joints by their joint_states names,
    with the actuator limits; a limited slew is revolute, the default (+-1e6 rad) continuous."""
    robot = parse(CUSTOM)
    children = [j.child for j in robot.joints]
    assert len(children) == len(set(children))  # no link has two parents
    links = {link.name for link in robot.links}
    assert set(children) | {'site'} == links
    assert robot.get_root() == 'site'
    joints = {j.name: j for j in robot.joints}
    assert set(JOINT_NAMES) <= set(joints)
    for name in JOINT_NAMES:
        limit = joints[name].limit
        assert (limit.lower, limit.upper, limit.velocity) == (
            CUSTOM.get(f'joints.{name}.min', config.defaults()[f'joints.{name}.min']),
            CUSTOM.get(f'joints.{name}.max', config.defaults()[f'joints.{name}.max']),
            CUSTOM.get(f'joints.{name}.max_velocity', config.defaults()[f'joints.{name}.max_velocity']),
        ), name
        assert limit.effort == 0.0
    assert {j.name: j.type for j in robot.joints if j.name in JOINT_NAMES} == {
        'slew': 'revolute', 'luff': 'revolute', 'telescope': 'prismatic', 'winch': 'prismatic'}
    assert {link.name for link in robot.links if link.visual} == {'crane/base', 'crane/turret', 'crane/boom',
                                                                  'crane/boom_head'}
    default = {j.name: j for j in parse({}).joints}
    assert default['slew'].type == 'continuous'
    assert default['slew'].limit.velocity == config.defaults()['joints.slew.max_velocity']


def test_the_urdf_parameters_are_what_the_urdf_is_made_of() -> None:
    """Changing any parameter named in URDF_PARAMETERS changes the URDF; changing any other does not."""
    base = crane_urdf({})
    for spec in config.PARAMETERS:
        if spec.kind == 'double':
            limited = {'joints.slew.min': -1.0, 'joints.slew.max': 1.0}  # a continuous slew has no limits to change
            value = limited.get(spec.name, spec.default * 0.5 + 0.25 if spec.default else 0.5)
        elif spec.choices:
            value = next(c for c in spec.choices if c != spec.default)
        else:
            continue
        try:
            text = crane_urdf({spec.name: value})
        except ParameterError:
            continue  # a value outside the parameter's own rules
        assert (text != base) == (spec.name in URDF_PARAMETERS), spec.name
    assert crane_urdf({'boom_tip_frame_id': 'a/tip'}) != base


def test_bad_frames_are_refused_by_name() -> None:
    """A frame id that TF refuses names its parameter, as the node's TF does."""
    with pytest.raises(ParameterError, match='boom_tip_frame_id'):
        crane_urdf({'boom_tip_frame_id': '/tip'})


def test_the_ros2_control_block_is_the_topic_hardware_interface_of_the_four_joints() -> None:
    """Plugin, the node's topics, threshold -1; per joint the parameter's command interface and
    position (from the initial joint position), velocity, effort states; all URDF joints."""
    text = crane_urdf({'joints.winch.command_interface': 'position', 'crane.initial.luff': 0.5, 'rope.length': 7.0},
                      {'joint_commands': '/c/joint_commands', 'joint_states': '/c/joint_states'})
    block = Block.from_urdf(text)
    assert block.plugin == 'joint_state_topic_hardware_interface/JointStateTopicSystem'
    assert block.params == {'joint_commands_topic': '/c/joint_commands', 'joint_states_topic': '/c/joint_states',
                            'trigger_joint_command_threshold': '-1.0'}
    assert [(j.name, j.commands, j.states) for j in block.joints] == [
        (name, ['position' if name == 'winch' else 'velocity'], ['position', 'velocity', 'effort'])
        for name in JOINT_NAMES]
    assert [j.initial['position'] for j in block.joints] == [math.pi / 2, 8.0, 0.5, 7.0]
    assert {j.name for j in block.joints} <= {j.name for j in URDF.from_xml_string(text.encode()).joints}


def test_the_command_line_prints_the_nodes_urdf(tmp_path: Path) -> None:
    """crane-wind-sim urdf gives crane_urdf() of the same parameters; a bad one is one line, exit 2."""
    params = ROOT / 'msg_config' / 'paper_crane.yaml'
    args = [sys.executable, '-m', 'crane_wind_sim', 'urdf', '--params', str(params), '-p', 'joints.luff.max:=1.2',
            '--joint-states-topic', '/crane/joint_states']
    result = subprocess.run(args, capture_output=True, text=True, timeout=60, check=True)
    values = config.resolve([params], ['joints.luff.max:=1.2'])
    assert result.stdout == crane_urdf(values, {'joint_commands': '/joint_commands',
                                                'joint_states': '/crane/joint_states'})
    bad = subprocess.run([*args[:4], '-p', 'joints.luff.command_interface:=torque'], capture_output=True, text=True,
                         timeout=60, check=False)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "crane-wind-sim: error: parameter 'joints.luff.command_interface' must be one of velocity, position, "
        "got 'torque'"]
