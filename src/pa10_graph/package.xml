<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pa10_graph</name>
  <version>0.1.0</version>
  <description>The graph contract of the PA10 moving-base workspace, pure Python (no rclpy): the topic table, QoS depth, stamp helpers, the /platform/motion layout and the parameter-schema machinery.</description>
  <maintainer email="pa10@example.org">PA10 moving-base project</maintainer>
  <license>Apache-2.0</license>
  <!-- run dependencies: what the package imports (rosdep keys; checked against rosdistro's
       rosdep/base.yaml, rosdep/python.yaml and jazzy/distribution.yaml) -->
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>trajectory_msgs</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>cuesim_bridge</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
