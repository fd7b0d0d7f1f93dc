<?xml version="1.0"?>
<package format="3">
  <name>simcore</name>
  <version>0.1.0</version>
  <description>ODE hand-to-handle simulation (Algorithm 1) with a pybind11 Python module. No ROS inside.</description>
  <maintainer email="hand-grip@example.com">hand-grip</maintainer>
  <license>MIT</license>

  <buildtool_depend>cmake</buildtool_depend>
  <build_depend>libode-dev</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <build_depend>python3-dev</build_depend>
  <exec_depend>libode-dev</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
