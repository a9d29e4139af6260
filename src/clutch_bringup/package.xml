<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>clutch_bringup</name>
  <version>0.1.0</version>
  <description>Launch files, scenario configurations, the offline coupled simulation and the suite runner of clutch-hil.</description>
  <maintainer email="dev@clutch-hil.invalid">clutch-hil developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>clutch_msgs</exec_depend>
  <exec_depend>clutch_common</exec_depend>
  <exec_depend>clutch_dynamics</exec_depend>
  <exec_depend>clutch_thermal</exec_depend>
  <exec_depend>clutch_driver_input</exec_depend>
  <exec_depend>clutch_bag</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
