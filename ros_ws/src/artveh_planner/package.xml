<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>artveh_planner</name>
  <version>0.1.0</version>
  <description>Bug-like online planner with Bezier smoothing and the coordinate converter (path to displacement, heading and curvature errors).</description>
  <maintainer email="dev@artveh.invalid">artveh developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>artveh_model</exec_depend>
  <exec_depend>artveh_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
