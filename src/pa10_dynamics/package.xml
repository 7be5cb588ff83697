<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pa10_dynamics</name>
  <version>0.1.0</version>
  <description>Rigid-body dynamics of the Mitsubishi PA10-6CE on a fixed or moving base (Wronka 2010), on Pinocchio.</description>
  <maintainer email="pa10@example.org">PA10 moving-base project</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
