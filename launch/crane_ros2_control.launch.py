"""The crane under ros2_control (Jazzy): the simulator, a controller manager, the controllers, TF.

    ros2 launch crane_wind_sim crane_ros2_control.launch.py [controller:=joint_trajectory_controller]

- crane_sim, the simulator, with msg_config/paper_crane.yaml: it publishes the crane's URDF on
  /robot_description, with a <ros2_control> block for
  joint_state_topic_hardware_interface/JointStateTopicSystem on its joint topics. Its joint topics
  are remapped to /crane/joint_commands and /crane/joint_states, so that the joint_state_broadcaster
  alone publishes /joint_states. It leaves the crane's frames to robot_state_publisher
  (publish_boom_tip_tf: false) and publishes world -> load itself.
- ros2_control_node, the controller manager, with msg_config/ros2_controllers.yaml; it takes the
  URDF from /robot_description.
- spawners: joint_state_broadcaster and the controller chosen by `controller` (active), the other
  one loaded inactive.
- robot_state_publisher, with the same URDF (printed by `crane-wind-sim urdf`), fed by the
  broadcaster's /joint_states; its own copy of robot_description goes to a topic of its own.

docs/ros2-control.md says more.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import Command, LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import ExecutableInPackage, FindPackageShare

PACKAGE = 'crane_wind_sim'
CONTROLLERS = ('forward_velocity_controller', 'joint_trajectory_controller')


def generate_launch_description() -> LaunchDescription:
    """Return the launch description."""
    share = FindPackageShare(PACKAGE)
    params = PathJoinSubstitution([share, 'msg_config', 'paper_crane.yaml'])
    controllers = PathJoinSubstitution([share, 'msg_config', 'ros2_controllers.yaml'])
    controller = LaunchConfiguration('controller')
    urdf = Command([ExecutableInPackage('crane-wind-sim', PACKAGE), ' urdf --params ', params])
    other = PythonExpression([f'{CONTROLLERS[1]!r} if ', f'{CONTROLLERS[0]!r} == ', "'", controller, "'",
                              f' else {CONTROLLERS[0]!r}'])
    return LaunchDescription([
        DeclareLaunchArgument('controller', default_value=CONTROLLERS[0], choices=list(CONTROLLERS),
                              description='The controller to activate (the other is loaded inactive).'),
        Node(package=PACKAGE, executable='crane_sim', output='screen',
             parameters=[params, {'publish_boom_tip_tf': False}],
             remappings=[('joint_states', '/crane/joint_states'), ('joint_commands', '/crane/joint_commands')]),
        Node(package='controller_manager', executable='ros2_control_node', output='screen',
             parameters=[controllers], remappings=[('~/robot_description', '/robot_description')]),
        Node(package='controller_manager', executable='spawner', arguments=['joint_state_broadcaster']),
        Node(package='controller_manager', executable='spawner', arguments=[controller]),
        Node(package='controller_manager', executable='spawner', arguments=[other, '--inactive']),
        Node(package='robot_state_publisher', executable='robot_state_publisher', output='screen',
             parameters=[{'robot_description': ParameterValue(urdf, value_type=str)}],
             remappings=[('robot_description', 'robot_state_publisher/robot_description')]),
    ])
