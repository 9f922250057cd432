<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coop_control</name>
  <version>0.1.0</version>
  <description>ROS-free library: every algorithm of the paper (LIP, IS-MPC, observer, admittance, footstep planners, WBC).</description>
  <maintainer email="dev@coop-transport.org">coop-transport developers</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
