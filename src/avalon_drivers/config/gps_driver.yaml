# gps_driver: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_drivers gps_driver --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    port: "/dev/ttyUSB0"  # pyserial URL (/dev/ttyUSB0, socket://host:port, rfc2217://, loop://) or file://PATH to replay a log (read-only: the port is opened at start-up)
    baudrate: 4800  # serial baud rate (read-only: the port is opened at start-up)
    replay_rate_hz: 0.0  # file:// replay: lines per second, 0 = as fast as possible (read-only: the replay is paced as the file is opened, at start-up)
    replay_loop: false  # file:// replay: start again at the end (read-only: the replay is paced as the file is opened, at start-up)
    replay_start_delay_s: 0.0  # file:// replay: wait this long before the first line, s (read-only: the replay is paced as the file is opened, at start-up)
    accept_missing_checksum: false  # accept sentences without *HH (counted in missing_checksum)
    max_line_len: 256  # longest sentence in bytes; longer ones are dropped
    reconnect_max_s: 1.0  # longest wait between reconnect attempts, s
    diagnostics_period_s: 1.0  # diagnostics publishing period, s (read-only: the diagnostics timer is created at start-up)
    publisher_qos: "sensor"  # 'sensor' (best effort, keep last 5: live data) or 'reliable' (reliable, keep last publisher_depth: lossless replays) (read-only: the publishers are created with their QoS at start-up)
    publisher_depth: 1000  # history depth of 'reliable' publishers (read-only: the publishers are created with their QoS at start-up)
    max_queue_bytes: 4000000  # bytes read but not decoded yet; a chunk beyond this is dropped (counted as queue_dropped_bytes)
    stale_after_s: 3.0  # diagnostics warn when no valid sample came for this long, s
    uere_m: 3.0  # user equivalent range error, m: horizontal sigma = HDOP * uere_m
    heading_variance: 0.0003  # heading variance, rad^2
    one_fix_per_epoch: true  # skip a fix with the same UTC time as the last one
    frame_id: "gps"  # frame_id of gps/fix
