description: >-
  On the boat: the four drivers on their serial ports and the whole stack, real time.
  Set the ports (pyserial URLs) and the servo calibration below, or in a params file.
use_sim_time: false
restart: {max_restarts: 10, backoff_initial_s: 0.5, backoff_max_s: 10.0, stable_after_s: 60.0}
nodes:
  - name: gps_driver
    package: avalon_drivers
    executable: gps_driver
    parameters: {port: /dev/ttyUSB0, baudrate: 4800}
  - name: imu_driver
    package: avalon_drivers
    executable: imu_driver
    parameters: {port: /dev/ttyUSB1, baudrate: 115200}
  - name: ais_driver
    package: avalon_drivers
    executable: ais_driver
    parameters: {port: /dev/ttyUSB2, baudrate: 38400}
  - name: servo_driver
    package: avalon_drivers
    executable: servo_driver
    parameters: {port: /dev/ttyACM0, command_timeout_s: 1.0}
  # the weather router: set forecast_files and destination_latitude/_longitude in a params
  # file, or load a forecast at sea with the router/load_forecast service
  - name: router
    package: avalon_nav
    executable: router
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
    parameters:
      expected_nodes: [gps_driver, imu_driver, ais_driver, servo_driver, router, skipper, navigator, avoidance, sailor]
