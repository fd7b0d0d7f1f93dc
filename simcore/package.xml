<?xml version="1.0"?>
<package format="3">
  <name>simcore</name>
  <version>0.1.0</version>
  <description>ODE hand-to-handle simulation (Algorithm 1) with a pybind11 Python module. No ROS inside.</description>
  <maintainer email="hand-grip@example.invalid">hand-grip developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>cmake</buildtool_depend>
  <!-- ODE (Debian libode-dev, double precision) has no rosdep key: apt-get install libode-dev -->
  <build_depend>pybind11-dev</build_depend>
  <build_depend>python3-dev</build_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
