<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coop_sim</name>
  <version>0.1.0</version>
  <description>MuJoCo world, scenario files, simulator node, metrics, MCAP record and replay.</description>
  <maintainer email="dev@coop-transport.org">coop-transport developers</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>coop_msgs</exec_depend>
  <exec_depend>coop_ros</exec_depend>
  <exec_depend>coop_control</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
