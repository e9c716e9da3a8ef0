<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>parasync_core</name>
  <version>0.1.0</version>
  <description>ROS-free numerical core of ParaSync: TAPMP kinematics and dynamics, plant model, synchronization
    controllers (SC-DC, APD-DC, PD, SPD, TDE), references, metrics and the in-process runner.</description>
  <maintainer email="parasync@users.noreply.github.com">ParaSync developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
