<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>artveh_estimation</name>
  <version>0.1.0</version>
  <description>Slip estimation: an extended Kalman filter on the slip kinematics (thesis eq 2.18) fusing pose, articulation, speed and yaw-rate sensors into pose, speed, articulation and front/rear slip estimates with covariances.</description>
  <maintainer email="dev@artveh.invalid">artveh developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>artveh_model</exec_depend>
  <exec_depend>artveh_ros</exec_depend>
  <!-- the sensors' schedules (lockstep) and their default noise; the ROS-free closed loop -->
  <exec_depend>artveh_sim</exec_depend>
  <!-- the ROS-free closed loop only (artveh_estimation.closed_loop) -->
  <exec_depend>artveh_mpc</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
