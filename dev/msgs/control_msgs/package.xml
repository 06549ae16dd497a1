<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>control_msgs</name>
  <version>5.8.0</version>
  <description>
    control_msgs/action/FollowJointTrajectory and the tolerances it holds, with the names, fields,
    types and constants of ROS 2 Jazzy's control_msgs (so the same types and type hashes), for
    machines with ROS from PyPI wheels, where control_msgs is missing. Built by dev/build_msgs; a
    full ROS install has the real package.
  </description>
  <maintainer email="crane_wind_sim@example.com">crane_wind_sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
