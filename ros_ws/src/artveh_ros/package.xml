<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>artveh_ros</name>
  <version>0.1.0</version>
  <description>The thin ROS 2 layer shared by every artveh node wrapper: process entry point and executor, the QoS profiles of the lockstep protocol, parameter declaration. No vehicle logic lives here.</description>
  <maintainer email="dev@artveh.invalid">artveh developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>artveh_model</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
