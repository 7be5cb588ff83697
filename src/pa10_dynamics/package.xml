<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pa10_dynamics</name>
  <version>0.1.0</version>
  <description>Rigid-body dynamics of the Mitsubishi PA10-6CE on a fixed or moving base (Wronka 2010), on Pinocchio.</description>
  <maintainer email="pa10@example.org">PA10 moving-base project</maintainer>
  <license>Apache-2.0</license>
  <!-- run dependencies: what the package imports (rosdep keys; checked against rosdistro's
       rosdep/base.yaml, rosdep/python.yaml and jazzy/distribution.yaml) -->
  <!-- pinocchio: the ROS package of the Jazzy distribution (ros-jazzy-pinocchio, Python bindings -->
  <!-- included); pip installs the same library as 'pin' -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
