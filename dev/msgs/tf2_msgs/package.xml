<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.1.0</version>
  <description>
    tf2_msgs/msg/TFMessage alone, with the name and definition of ROS 2 Jazzy's tf2_msgs (so the
    same type and type hash), for machines with ROS from PyPI wheels, where tf2_msgs is missing.
    Built by dev/build_msgs; a full ROS install has the real package.
  </description>
  <maintainer email="crane_wind_sim@example.com">crane_wind_sim maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
