# ros2_control controllers for the crane (Jazzy), for the controller manager of
# launch/crane_ros2_control.launch.py; docs/ros2-control.md says how to run them.
#
# The hardware is the simulator node, through joint_state_topic_hardware_interface/
# JointStateTopicSystem, configured by the <ros2_control> block of the URDF the node publishes on
# robot_description. There every joint has the command interface of its
# joints.<name>.command_interface parameter (velocity by default) and the state interfaces
# position, velocity and effort. The forward velocity controller and the trajectory controller
# claim the same velocity interfaces: one of them is active at a time (the launch file starts the
# first; switch with `ros2 control switch_controllers`).
controller_manager:
  ros__parameters:
    update_rate: 100  # Hz, the node's tick rate (rate_hz)

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

    forward_velocity_controller:
      type: velocity_controllers/JointGroupVelocityController

    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController

forward_velocity_controller:
  ros__parameters:
    # Commands on ~/commands (std_msgs/Float64MultiArray), rad/s and m/s in this order.
    joints: [slew, telescope, luff, winch]

joint_trajectory_controller:
  ros__parameters:
    joints: [slew, telescope, luff, winch]
    command_interfaces: [velocity]
    state_interfaces: [position, velocity]
    allow_partial_joints_goal: true
    # Velocity commands: the trajectory's velocity fed forward, the position error fed back.
    gains:
      slew: {p: 1.0, i: 0.0, d: 0.0, ff_velocity_scale: 1.0}
      telescope: {p: 1.0, i: 0.0, d: 0.0, ff_velocity_scale: 1.0}
      luff: {p: 1.0, i: 0.0, d: 0.0, ff_velocity_scale: 1.0}
      winch: {p: 1.0, i: 0.0, d: 0.0, ff_velocity_scale: 1.0}
    constraints:
      stopped_velocity_tolerance: 0.01
      goal_time: 2.0
      slew: {trajectory: 0.1, goal: 0.01}
      telescope: {trajectory: 0.2, goal: 0.02}
      luff: {trajectory: 0.05, goal: 0.005}
      winch: {trajectory: 0.2, goal: 0.02}
