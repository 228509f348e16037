# health_monitor: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_health health_monitor --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    sensors: ["gps", "imu", "wind"]  # monitored sensor streams (gps, imu, wind) (read-only: the sensor checkers are made at start-up)
    # expected_nodes: []  (not settable in a params file) nodes reported STALE if never heard (read-only: the node table starts with them; a node heard later is tracked anyway)
    # critical_nodes: []  (not settable in a params file) nodes whose loss forces the safe mode; empty = all
    rate_hz: 10.0  # monitor tick rate, Hz (heartbeat counters count ticks)
    heartbeat_timeout_s: 1.0  # silence after which a node is not running, s (2 missed 2 Hz beats)
    restart_enabled: true  # ask the launcher to restart dead nodes
    restart_grace_s: 5.0  # wait for a heartbeat after a restart request, s
    restart_backoff_s: 1.0  # first back-off after a failed restart, s
    restart_backoff_max_s: 30.0  # largest back-off, s
    max_restart_failures: 3  # failures before escalating to ERROR
    restart_stable_s: 30.0  # alive this long after a restart = recovered, s
    gps_max_speed_mps: 5.0  # fastest the boat can move, m/s
    gps_assumed_std_m: 2.0  # fix 1-sigma when NavSatFix carries no covariance, m
    gps_identical_is_fault: false  # bitwise repeated fixes are a freeze (receiver always noisy)
    imu_max_yaw_rate_rad_s: 1.0  # fastest yaw, rad/s
    imu_identical_is_fault: true  # bitwise repeated IMU samples are a freeze (gyro always noisy)
    wind_identical_is_fault: false  # bitwise repeated wind samples are a freeze (false for real, damped instruments)
    freeze_window_s: 2.0  # freeze window, s
    stale_periods: 2.5  # stale after this many expected periods
    stability_threshold_rad_s: 0.09  # e_SI threshold, rad/s (nominal 0.6 m sea: max 0.056 over 3 h)
    stability_window_s: 10.0  # e_SI window, s
    stability_surge_gate_mps2: 1.0  # the flag is held while the measured surge acceleration exceeds the model's by this much (surf riding), m/s^2
    stability_hold_s: 3.0  # e_SI must stay above the threshold this long before the flag goes up, s
    stability_statistic: "bias"  # e_SI over the window: bias = |mean error| (wave yaw averages out), mean_abs = mean |error| (eq. 28 as printed)
    stability_horizon_steps: 10  # eq. 26 chained over this many IMU steps (1 = one step)
    limit_cycle_enabled: true  # flag a steering limit cycle (rudder feeding a yaw oscillation) as unstable
    limit_cycle_window_s: 75.0  # limit-cycle window, s (holds min_half_cycles of the slowest cycle)
    limit_cycle_rudder_amplitude_rad: 0.2  # a large rudder swing reaches this far from zero, rad (kp 8: 0.52 stop to stop, 0.25-0.5 within the rudder travel budget)
    limit_cycle_yaw_amplitude_rad_s: 0.15  # a large yaw-rate swing reaches this far from its slow mean, rad/s
    limit_cycle_min_half_cycles: 6  # large rudder and yaw half-cycles in the window to flag
    limit_cycle_clear_half_cycles: 2  # clear at this many large half-cycles or fewer (hysteresis)
    limit_cycle_max_half_period_s: 15.0  # longest half-cycle counted as oscillation, s
    limit_cycle_period_ratio_max: 1.5  # rudder and yaw-rate half-periods agree within this ratio
    limit_cycle_min_correlation: 0.3  # rudder-yaw rate correlation to flag (> 0: the rudder feeds the oscillation; a stable controller in waves is < 0)
    limit_cycle_clear_correlation: 0.1  # clear below this correlation (hysteresis)
    limit_cycle_highpass_s: 3.0  # high-pass time constant before the correlation (removes turns), s
    stability_sway: "model"  # sway velocity for eq. 26: model = quasi-static drift of the boat model (immune to current and compass bias), gps = from course/speed over ground
    rudder_tolerance_rad: 0.05  # tracking error tolerance, rad
    rudder_window_s: 1.0  # error must persist this long, s
    servo_rate_rad_s: 1.0  # servo slew rate of the reference, rad/s
    rudder_max_angle_rad: 0.52  # rudder end stop, rad
    failsafe_dwell_s: 3.0  # wait before stepping down to a milder mode, s
    use_model: true  # yaw-rate residual with the shared boat model
    boat_params: ""  # boat parameter YAML ('' = defaults)
    # lockstep_inputs: []  (not settable in a params file) inputs from other lockstep nodes a tick at t_k takes only up to t_k-1, waiting for them ('topic' = every period, 'topic@P' = a node ticking every P s); unset = none (not in a lockstep simulation) (read-only: the gated subscriptions are made at start-up)
    lockstep_input_timeout_s: 1.0  # wall seconds a tick waits for its lockstep inputs before it runs anyway
