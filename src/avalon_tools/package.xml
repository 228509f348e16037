<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>avalon_tools</name>
  <version>0.1.0</version>
  <description>Launcher and the avalon CLI: launch, run, topic, bag, plot, dashboard, bench.</description>
  <maintainer email="dev@avalon.invalid">Avalon developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>avalon_common</exec_depend>
  <exec_depend>avalon_control</exec_depend>
  <exec_depend>avalon_drivers</exec_depend>
  <exec_depend>avalon_health</exec_depend>
  <exec_depend>avalon_msgs</exec_depend>
  <exec_depend>avalon_nav</exec_depend>
  <exec_depend>avalon_sim</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-aiohttp</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pip: dask==2026.8.0 (no rosdep key) -->
  <!-- pip: distributed==2026.8.0 (no rosdep key) -->
  <!-- pip: foxglove-sdk==0.30.3 (no rosdep key) -->
  <!-- pip: lz4==4.4.5 (no rosdep key) -->
  <!-- pip: mcap==1.6.0 (no rosdep key) -->
  <!-- pip: pyarrow==26.0.1 (no rosdep key) -->
  <!-- pip: zstandard==0.26.0 (no rosdep key) -->
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
