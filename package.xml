<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>snake_statics_ros</name>
  <version>0.1.0</version>
  <description>Live shape and tip-pose estimation of cable-driven rolling-joint snake robots from
    cable tensions and base orientation, with the links' gravity compensated (static model of
    Hu et al., Robotics 2023). Python core (snake_statics_core; its engine, the tension reader and the CSV numbers compiled from
    C) and a thin rclpy node.</description>
  <maintainer email="maintainers@snake-statics.invalid">snake-statics maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <!-- the compiled code (snake_statics_core/native/*.c, snake_statics_core/io/cdrread.c and csvtext.c): a C
       compiler and Python's headers -->
  <build_depend>python3-dev</build_depend>
  <build_depend>python3-setuptools</build_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <!-- the versions setup.py's install_requires states (tests/test_packaging.py holds them equal) -->
  <exec_depend version_gte="1.24">python3-numpy</exec_depend>
  <exec_depend version_gte="1.10">python3-scipy</exec_depend>
  <exec_depend version_gte="6">python3-yaml</exec_depend>
  <exec_depend version_gte="0.11" version_lt="0.12">python3-rosbags-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend version_gte="4.60">python3-tqdm</exec_depend>
  <!-- dask.distributed: the engine of a dataset replay and of a parallel diagnosis (a local cluster of
       processes, or the user's) -->
  <exec_depend version_gte="2024.1">python3-dask</exec_depend>
  <exec_depend version_gte="2024.1">python3-distributed</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
