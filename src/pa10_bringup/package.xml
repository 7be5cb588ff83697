<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pa10_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up: the launcher, the recorder and bag player nodes, the parameter client and the pa10 command.</description>
  <maintainer email="pa10@example.org">PA10 moving-base project</maintainer>
  <license>Apache-2.0</license>
  <!-- run dependencies: what the package imports (rosdep keys; checked against rosdistro's
       rosdep/base.yaml, rosdep/python.yaml and jazzy/distribution.yaml) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>pa10_ros</exec_depend>
  <exec_depend>pa10_dynamics</exec_depend>
  <exec_depend>pa10_controllers</exec_depend>
  <exec_depend>pa10_sim</exec_depend>
  <exec_depend>cuesim_bridge</exec_depend>
  <exec_depend>base_sensors</exec_depend>
  <exec_depend>pa10_bags</exec_depend>
  <exec_depend>pa10_metrics</exec_depend>
  <exec_depend>pa10_lab</exec_depend>
  <exec_depend>pa10_analysis</exec_depend>
  <exec_depend>pa10_identify</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>pa10_graph</exec_depend>
  <!-- pa10_bringup.graph reads the viz node's schema from pa10_description and starts pa10_viz_node -->
  <exec_depend>pa10_description</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>pa10_fidelity</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
