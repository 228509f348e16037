description: >
  Hardware-in-the-loop: the simulator speaks real protocol over ptys (serial_bridge:
  NMEA GPS + MWV wind, VectorNav IMU, AIVDM, an emulated Pololu Maestro) and the real
  drivers read them, so the whole chain runs: sim -> pty -> driver -> stack -> servo
  driver -> pty -> sim. The simulator's own sensor topics are remapped into sim/ (the
  drivers own the real names); it follows sim/servo_command (the Maestro targets).
  Paced, not lockstep (a serial line has no lockstep): time_factor 4 keeps the drivers
  and the stack up on a 2-core machine. Ports: /tmp/avalon-hil/{gps,imu,ais,maestro}.

use_sim_time: true
restart: {max_restarts: 5, backoff_initial_s: 0.5, backoff_max_s: 8.0, stable_after_s: 30.0}
shutdown: {sigint_timeout_s: 5.0, sigterm_timeout_s: 3.0}

nodes:
  # The ptys first, so the drivers find their ports at once.
  - name: serial_bridge
    package: avalon_sim
    executable: serial_bridge
    parameters:
      link_dir: /tmp/avalon-hil
      uere_m: 3.0                  # = gps_driver uere_m: HDOP carries the accuracy
      position_feedback: sim       # the servo driver reads the simulated servo angles

  - name: gps_driver
    package: avalon_drivers
    executable: gps_driver
    parameters: {port: /tmp/avalon-hil/gps, baudrate: 4800, uere_m: 3.0}

  - name: imu_driver
    package: avalon_drivers
    executable: imu_driver
    parameters: {port: /tmp/avalon-hil/imu, baudrate: 115200}

  - name: ais_driver
    package: avalon_drivers
    executable: ais_driver
    parameters: {port: /tmp/avalon-hil/ais, baudrate: 38400}

  - name: servo_driver
    package: avalon_drivers
    executable: servo_driver
    # /clock comes once per 0.1 s control period: a faster sim-time loop would only
    # repeat itself. The replies cross a pty, well inside read_timeout_s.
    parameters: {port: /tmp/avalon-hil/maestro, rate_hz: 10.0, command_timeout_s: 1.0}

  # The stack, as in the sim profile. lockstep: the sailor and navigator tick when the
  # IMU sample of their period arrives (here from imu_driver), the timer being a fallback.
  - name: skipper
    package: avalon_nav
    executable: skipper
    parameters: {status_rate_hz: 1.0}

  - name: avoidance
    package: avalon_nav
    executable: avoidance
    parameters: {rate_hz: 1.0}

  - name: navigator
    package: avalon_nav
    executable: navigator
    parameters: {rate_hz: 5.0, lockstep: true}

  - name: sailor
    package: avalon_control
    executable: sailor
    parameters: {rate_hz: 10.0, lockstep: true}

  - name: health_monitor
    package: avalon_health
    executable: health_monitor
    parameters:
      expected_nodes: [serial_bridge, gps_driver, imu_driver, ais_driver, servo_driver,
                       skipper, avoidance, navigator, sailor, simulator]
      # Heartbeat silence is counted in sim time, and the simulator beats at 2 Hz of WALL
      # time (it does not run on sim time): at time_factor F it beats every 0.5 F sim s.
      # Keep this well above 0.5 F (4 -> 2 s between beats; 10 s = 2.5 wall s).
      heartbeat_timeout_s: 10.0
      # Command -> measured angle crosses the servo driver's 10 Hz loop, two ptys and a
      # sim period (~0.3 s); 2 s leaves room for a loaded machine's wall jitter x F.
      rudder_window_s: 2.0
      # The drivers stamp at reception with the node clock, which moves in /clock steps
      # of one control period (0.1 s): a sample can look a period older than it is, and a
      # loaded machine adds wall-time jitter x F. 10 periods: IMU stale after 1 s, GPS 2 s.
      stale_periods: 10.0

  - name: simulator
    package: avalon_sim
    executable: simulator
    respawn: false                 # a restarted simulator would restart the scenario
    use_sim_time: false            # it makes the sim time
    parameters:
      scenario: default
      mode: time_factor            # lockstep cannot work across serial lines
      time_factor: 4.0
      # A late callback catches up at most 3 periods, else the run slows down: during a
      # burst the simulator reads no servo command, which a serial loop cannot take.
      max_burst_periods: 3
      publish_route: true
    remap:
      gps/fix: sim/gps/fix
      gps/vel: sim/gps/vel
      imu/data: sim/imu/data
      wind/apparent: sim/wind/apparent
      ais/report: sim/ais/report
      actuators/state: sim/actuators/state
      control/actuators: sim/servo_command
