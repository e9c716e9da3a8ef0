<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>parasync_tune</name>
  <version>0.1.0</version>
  <description>ParaSync sweeps and robust gain tuning: Monte-Carlo and grid sweeps of the in-process core on a Dask
    distributed cluster (a LocalCluster or any scheduler), Parquet result tables, automatic gain tuning with Optuna
    over perturbed plants. ROS-free; needs the Python packages distributed, optuna and pyarrow (pip; no rosdep
    keys, see setup.py).</description>
  <maintainer email="parasync@users.noreply.github.com">ParaSync developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>parasync_core</exec_depend>
  <exec_depend>parasync_record</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
