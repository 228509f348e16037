description: >-
  Replay: a recorded bag's sensor topics drive the stack (set the bag path with
  AVALON_BAG=/path/to/bag). The player publishes /clock from the bag and only the sensor
  topics, so the stack recomputes navigation, control and health from the recorded data.
use_sim_time: true
nodes:
  - name: player
    package: avalon_tools
    executable: player
    use_sim_time: false
    respawn: false
    args: [$AVALON_BAG, --clock, --topics, /gps/fix, /gps/vel, /imu/data, /wind/apparent,
           /ais/report, /actuators/state, /mission/route]
  - name: skipper
    package: avalon_nav
    executable: skipper
  - name: navigator
    package: avalon_nav
    executable: navigator
  - name: avoidance
    package: avalon_nav
    executable: avoidance
  - name: sailor
    package: avalon_control
    executable: sailor
  - name: health_monitor
    package: avalon_health
    executable: health_monitor
