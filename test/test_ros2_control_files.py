"""The shipped ros2_control files agree with the URDF's <ros2_control> block and with the package.

msg_config/ros2_controllers.yaml and launch/crane_ros2_control.launch.py run on a full ROS install
(controller_manager, ros2_controllers, launch_ros), which this suite has not: what they name is
checked here against what the node publishes and what setup.py installs.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import yaml

from crane_wind_sim import config
from crane_wind_sim.core import JOINT_NAMES
from crane_wind_sim.messages.urdf import crane_urdf

from .ros.topic_system import Block

ROOT = Path(__file__).resolve().parents[1]
CONTROLLERS = ROOT / 'msg_config' / 'ros2_controllers.yaml'
LAUNCH = ROOT / 'launch' / 'crane_ros2_control.launch.py'
TYPES = {
    'joint_state_broadcaster': 'joint_state_broadcaster/JointStateBroadcaster',
    'forward_velocity_controller': 'velocity_controllers/JointGroupVelocityController',
    'joint_trajectory_controller': 'joint_trajectory_controller/JointTrajectoryController',
}


def test_the_controllers_claim_what_the_default_urdf_declares() -> None:
    """Every controller names the four joints, by interfaces the default <ros2_control> block has."""
    doc = yaml.safe_load(CONTROLLERS.read_text())
    manager = doc['controller_manager']['ros__parameters']
    assert manager['update_rate'] == config.defaults()['rate_hz']
    assert {name: manager[name]['type'] for name in TYPES} == TYPES
    block = Block.from_urdf(crane_urdf({}))
    commands = {j.name: set(j.commands) for j in block.joints}
    states = {j.name: set(j.states) for j in block.joints}
    forward = doc['forward_velocity_controller']['ros__parameters']
    assert forward['joints'] == list(JOINT_NAMES)
    assert all('velocity' in commands[j] for j in forward['joints'])
    jtc = doc['joint_trajectory_controller']['ros__parameters']
    assert jtc['joints'] == list(JOINT_NAMES)
    assert all(set(jtc['command_interfaces']) <= commands[j] for j in JOINT_NAMES)
    assert all(set(jtc['state_interfaces']) <= states[j] for j in JOINT_NAMES)
    assert set(jtc['gains']) == set(JOINT_NAMES)
    assert all(jtc['gains'][j]['ff_velocity_scale'] == 1.0 for j in JOINT_NAMES)  # velocity fed forward
    assert all(set(jtc['constraints'][j]) == {'trajectory', 'goal'} for j in JOINT_NAMES)


def test_the_launch_file_names_what_the_package_installs() -> None:
    """The launch file parses; its files, executables and controllers exist; setup.py installs it."""
    tree = ast.parse(LAUNCH.read_text())
    strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description' for n in tree.body)
    for name in ('paper_crane.yaml', 'ros2_controllers.yaml'):
        assert name in strings and (ROOT / 'msg_config' / name).is_file()
    setup = (ROOT / 'setup.py').read_text()
    scripts = set(re.findall(r"'([\w-]+) = crane_wind_sim", setup))
    assert {'crane_sim', 'crane-wind-sim'} <= scripts and {'crane_sim', 'crane-wind-sim'} <= strings
    assert "Path('launch').glob('*.launch.py')" in setup
    assert set(TYPES) <= strings  # the spawned controllers
    # The node's joint topics are remapped off /joint_states, which the broadcaster publishes.
    assert {'/crane/joint_states', '/crane/joint_commands'} <= strings
    package = (ROOT / 'package.xml').read_text()
    for dep in ('launch_ros', 'controller_manager', 'joint_state_topic_hardware_interface', 'robot_state_publisher'):
        assert f'<exec_depend>{dep}</exec_depend>' in package
