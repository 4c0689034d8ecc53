<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>drillriser_ros</name>
  <version>0.1.0</version>
  <description>
    Digital twin of a deep-water drilling riser: structural and hydrodynamic
    model, batch simulation, and ROS 2 publishing of the riser state.
  </description>
  <maintainer email="maintainers@users.noreply.drillriserros.example">drillriser_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- rig inputs: geodesy (GNSS to the well frame), NMEA 0183, serial ports -->
  <exec_depend>python3-pymap3d</exec_depend>
  <exec_depend>python3-pynmea2</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <!-- drillriser status: the terminal view of the live alarms -->
  <exec_depend>python3-rich</exec_depend>
  <!-- optional outputs and sweeps (setup.py extras io, sweep) -->
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- pip only: no rosdep key (rosdistro rosdep/python.yaml), install with pip:
       fatpack, mcap, rerun-sdk, dask, distributed, llvmlite -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
