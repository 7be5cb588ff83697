<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pa10_bags</name>
  <version>0.1.0</version>
  <description>rosbag2 (Jazzy, version 9) MCAP bags in pure Python: writer, reader, recover, message schema.</description>
  <maintainer email="pa10@example.org">PA10 moving-base project</maintainer>
  <license>Apache-2.0</license>
  <!-- run dependencies: what the package imports (rosdep keys; checked against rosdistro's
       rosdep/base.yaml, rosdep/python.yaml and jazzy/distribution.yaml) -->
  <exec_depend>pa10_dynamics</exec_depend>
  <exec_depend>pa10_graph</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- no rosdep key: mcap (the MCAP writer), zstandard and lz4 (the chunk compressions; mcap and
       rosbags need them too): pip requirements of setup.py, docs/ROS2.md -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>pa10_bringup</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
