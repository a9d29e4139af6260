<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>clutch_common</name>
  <version>0.1.0</version>
  <description>The wire contract of the clutch-hil suite in one place: QoS profiles, stamps, CDR codecs of the suite's messages, node parameter tables, the one main() of every node, real-time scheduling.</description>
  <maintainer email="dev@clutch-hil.invalid">clutch-hil developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>clutch_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
