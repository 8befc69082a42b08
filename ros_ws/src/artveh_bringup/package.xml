<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>artveh_bringup</name>
  <version>0.1.0</version>
  <description>What a launch package does, for the artveh graph: the nodes a scenario needs and their parameters, process supervision, the readiness monitor, the outcome decision and the summary of a run (run_scenario); the thesis reproduction and its report (reproduce_thesis).</description>
  <maintainer email="dev@artveh.invalid">artveh developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>artveh_model</exec_depend>
  <exec_depend>artveh_ros</exec_depend>
  <exec_depend>artveh_sim</exec_depend>
  <exec_depend>artveh_planner</exec_depend>
  <exec_depend>artveh_mpc</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
