<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>simulation_interfaces</name>
  <version>2.0.0</version>
  <description>
    The part of the ROS simulation standard (simulation_interfaces 2.0.0, as in ROS 2 Jazzy) that
    crane_sim offers: simulator features, simulation state, stepping, reset and entity states.
    Names, fields, types, defaults and constants are the standard's (so the same types and type
    hashes), for machines with ROS from PyPI wheels, where the package is missing. Built by
    dev/build_msgs; a full ROS install has the real package.
  </description>
  <maintainer email="crane_wind_sim@example.com">crane_wind_sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>action_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
