# Sailor parameters (ROS 2 parameter YAML) = the core defaults of
# avalon_control.core.sailor.SailorConfig. Units in the names; angles in rad.
# Use: ros2 run avalon_control sailor --ros-args --params-file <this file>
# ("/**" applies under any namespace and node name; a test checks the file against the node)
/**:
  ros__parameters:
    rate_hz: 10.0            # control rate, Hz (control_period_s follows it)
    lockstep: true           # tick t waits for imu/data stamped >= t
    gc_after_tick: true      # Python GC right after each step, not inside the IMU callback
    lockstep_input_timeout_s: 1.0  # wall s a tick waits for its lockstep inputs (lockstep_inputs: set by the sim profile)
    boat_params: ""          # boat parameter YAML for the inversion ('' = defaults)
    velocity_filter_s: 1.0
    rudder_mode: yaw_rate_cascade
    heading_pid.kp: 1.0
    heading_pid.ki: 0.0
    heading_pid.kd: 2.0
    heading_pid.integral_limit: 0.05
    heading_pid.derivative_filter_s: 0.0
    heading_pid.anti_windup: clamp
    heading_pid.tracking_time_s: 1.0
    yaw_rate_pid.kp: 1200.0
    yaw_rate_pid.ki: 1500.0
    yaw_rate_pid.kd: 0.0
    yaw_rate_pid.integral_limit: 600.0
    yaw_rate_pid.derivative_filter_s: 0.2
    yaw_rate_pid.anti_windup: clamp
    yaw_rate_pid.tracking_time_s: 1.0
    old_pid.kp: 1.0
    old_pid.ki: 0.1
    old_pid.kd: 0.5
    old_pid.integral_limit: 0.52
    old_pid.derivative_filter_s: 0.0
    old_pid.anti_windup: clamp
    old_pid.tracking_time_s: 1.0
    yaw_rate_max_rps: 0.2
    yaw_accel_max_rps2: 0.3
    yaw_accel_feedforward: true
    servo_lag_tolerance_rad: 0.017453292519943295
    yaw_rate_prediction: true
    torque_max_nm: 2000.0
    rudder_limit_rad: 0.52
    rudder_rate_max_rps: 0.6981317007977318
    inversion.bracket_halfwidth_rad: 0.12217304763960307
    inversion.widen_factor: 2.0
    inversion.monotone_samples: 3
    inversion.low_speed_mps: 0.25722222222222224
    leeway.enabled: true
    leeway.max_rad: 0.2617993877991494
    leeway.min_speed_mps: 0.3
    leeway.filter_s: 5.0
    heel_rudder_area: true
    sail.alpha_source: model   # model: drive-optimal angle of attack of the boat's sail; table: below
    sail.alpha_table_awa: [0.0, 0.4363323129985824, 0.6108652381980153, 0.8726646259971648, 1.2217304763960306, 1.5707963267948966, 1.9198621771937625, 2.2689280275926285, 2.6179938779914944, 2.8797932657906435, 3.141592653589793]
    sail.alpha_table_alpha: [0.0, 0.0, 0.24434609527920614, 0.2792526803190927, 0.29670597283903605, 0.3141592653589793, 0.3839724354387525, 0.6108652381980153, 1.0471975511965976, 1.3962634015954636, 1.5707963267948966]
    sail.depower_start_mps: 9.0
    sail.depower_full_mps: 20.0
    sail.heel_limit_enabled: true
    sail.heel_max_rad: 0.4363323129985824
    sail.heel_ease_band_rad: 0.17453292519943295
    sail.limit_rad: 1.5707963267948966
    sail.rate_max_rps: 0.3490658503988659
    sail.pos_boundaries_rad: [0.5235987755982988, 1.0471975511965976, 1.9198621771937625, 2.6179938779914944]
    sail.pos_hysteresis_rad: 0.08726646259971647
    sail.tack_hysteresis_rad: 0.08726646259971647
    # wave filter (avalon_control.core.wave_filter) and rudder shaping (core.shaping)
    wave_filter.mode: kalman
    wave_filter.lf_accel_std_rps2: 0.003
    wave_filter.bias_std_rps2: 0.002
    wave_filter.wave_yaw_rate_std_rps: 0.08726646259971647
    wave_filter.wave_damping: 0.1
    wave_filter.heading_noise_rad: 0.008726646259971648
    wave_filter.yaw_rate_noise_rps: 0.005235987755982988
    wave_filter.omega_initial_rps: 1.5
    wave_filter.omega_min_rps: 0.3
    wave_filter.omega_max_rps: 4.0
    wave_filter.omega_filter_s: 20.0
    wave_filter.omega_hysteresis_rps: 0.010471975511965976
    shaping.enabled: true
    response: 5.0
    shaping.deadband_max_rad: 0.017453292519943295
    shaping.energy_budget_wh_per_day: 10.0
    shaping.peak_factor_min: 2.0
    shaping.peak_factor_max: 10.0
    shaping.passthrough_min: 0.0
    shaping.passthrough_max: 1.0
    shaping.sea_rate_lo_rps: 0.12217304763960307
    shaping.sea_rate_hi_rps: 0.17453292519943295
    shaping.bandwidth_scale_min: 0.5
    shaping.bandwidth_scale_max: 2.0
    shaping.hinge_moment_floor_nm: 0.5
    shaping.travel_budget_min_rps: 0.02617993877991494
    shaping.travel_budget_max_rps: 0.23561944901923448
    shaping.travel_burst_s: 20.0
