<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>clutch_bag</name>
  <version>0.1.0</version>
  <description>MCAP (rosbag2 Jazzy layout) recorder, player, re-simulation and the inspect CLI for clutch-hil logs.</description>
  <maintainer email="dev@clutch-hil.invalid">clutch-hil developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>clutch_msgs</exec_depend>
  <exec_depend>clutch_common</exec_depend>
  <exec_depend>clutch_dynamics</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
