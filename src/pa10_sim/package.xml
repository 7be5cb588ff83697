<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pa10_sim</name>
  <version>0.1.0</version>
  <description>Simulated PA10-6CE on its moving base: the plant node.</description>
  <maintainer email="pa10@example.org">PA10 moving-base project</maintainer>
  <license>Apache-2.0</license>
  <!-- run dependencies: what the package imports (rosdep keys; checked against rosdistro's
       rosdep/base.yaml, rosdep/python.yaml and jazzy/distribution.yaml) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>pa10_ros</exec_depend>
  <exec_depend>pa10_dynamics</exec_depend>
  <exec_depend>cuesim_bridge</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>pa10_graph</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>pa10_controllers</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
