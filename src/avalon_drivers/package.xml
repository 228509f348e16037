<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>avalon_drivers</name>
  <version>0.1.0</version>
  <description>Drivers: NMEA GPS/wind, IMU, AIS, Pololu Maestro servos over pyserial URLs.</description>
  <maintainer email="dev@avalon.invalid">Avalon developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>avalon_common</exec_depend>
  <exec_depend>avalon_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pynmeagps-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <!-- pip: pyais==3.3.1 (no rosdep key) -->
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
