# servo_driver: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_drivers servo_driver --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    port: "/dev/ttyACM0"  # pyserial URL of the Maestro command port (read-only: the port is opened at start-up)
    baudrate: 115200  # serial baud rate (ignored on USB) (read-only: the port is opened at start-up)
    device_number: -1  # Pololu protocol device number, -1 = compact protocol (read-only: the protocol is chosen with the port, at start-up)
    rate_hz: 20.0  # command/feedback loop rate, Hz
    read_timeout_s: 0.05  # wait for position replies, s
    reconnect_max_s: 1.0  # longest wait between reconnects, s
    command_timeout_s: 1.0  # no command for this long -> safe position, s
    sail_eased_rad: 1.2  # boom angle of the safe position (magnitude), rad
    rudder_left.channel: 0  # rudder_left: Maestro channel
    rudder_left.center_us: 1500.0  # rudder_left: pulse at 0 rad, us
    rudder_left.us_per_rad: 900.0  # rudder_left: us per rad
    rudder_left.min_us: 1000.0  # rudder_left: lowest pulse, us
    rudder_left.max_us: 2000.0  # rudder_left: highest pulse, us
    rudder_left.reversed: false  # rudder_left: angle sign reversed
    rudder_right.channel: 1  # rudder_right: Maestro channel
    rudder_right.center_us: 1500.0  # rudder_right: pulse at 0 rad, us
    rudder_right.us_per_rad: 900.0  # rudder_right: us per rad
    rudder_right.min_us: 1000.0  # rudder_right: lowest pulse, us
    rudder_right.max_us: 2000.0  # rudder_right: highest pulse, us
    rudder_right.reversed: false  # rudder_right: angle sign reversed
    sail.channel: 2  # sail: Maestro channel
    sail.center_us: 1500.0  # sail: pulse at 0 rad, us
    sail.us_per_rad: 318.3098861837907  # sail: us per rad
    sail.min_us: 1000.0  # sail: lowest pulse, us
    sail.max_us: 2000.0  # sail: highest pulse, us
    sail.reversed: false  # sail: angle sign reversed
