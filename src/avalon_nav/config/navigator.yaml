# navigator: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_nav navigator --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    rate_hz: 5.0  # heading command rate, Hz
    lockstep: true  # compute tick t when imu/data stamped >= t arrives
    mode: "polar"  # navigator: 'polar' (VMG-optimal) or 'baseline' (ArduPilot-style) (read-only: it picks the default gains at start-up; the gains themselves change live)
    wind_window_s: 20.0  # true wind averaging window, s
    avoidance_timeout_s: 10.0  # ignore an avoidance/status older than this, s
    # origin_latitude: .nan  (not settable in a params file) deg, map origin (NaN = from mission/route) (read-only: the map origin is fixed at start-up)
    # origin_longitude: .nan  (not settable in a params file) deg, map origin (NaN = from mission/route) (read-only: the map origin is fixed at start-up)
    boat_params: ""  # boat parameter YAML for the polar ('' = defaults) (read-only: the boat model is loaded at start-up)
    xtrack_limit_m: 150.0  # corridor half width around the leg (minimum), m
    xtrack_leg_fraction: 0.15  # corridor half width as a fraction of the leg length (0 = fixed)
    header_tack_rad: 0.13962634015954636  # tack when headed by more than this from the slow mean wind, rad (inf = never)
    header_min_board_s: 60.0  # a header tack only when the lifted board to the other layline lasts this long, s
    baseline_no_go_rad: 0.7853981633974483  # baseline mode: fixed no-go/beat angle, rad
    min_maneuver_interval_s: 20.0  # minimum time between tacks/jibes, s
    wind_shift_threshold_rad: 0.13962634015954636  # wind shift that changes tack decisions, rad
    maneuver_tolerance_rad: 0.17453292519943295  # a manoeuvre ends within this heading error, rad
    maneuver_timeout_s: 40.0  # a manoeuvre ends after this time anyway, s
    irons_speed_mps: 0.3  # in irons below this speed (and half the close-hauled speed), m/s
    irons_time_s: 6.0  # in irons after this long slow inside the no-go zone, s
    recovery_reach_rad: 1.5707963267948966  # irons recovery: true wind angle of the reach, rad
    hold_reach_rad: 1.7453292519943295  # station keeping: true wind angle of the reaches, rad
    # lockstep_inputs: []  (not settable in a params file) inputs from other lockstep nodes a tick at t_k takes only up to t_k-1, waiting for them ('topic' = every period, 'topic@P' = a node ticking every P s); unset = none (not in a lockstep simulation) (read-only: the gated subscriptions are made at start-up)
    lockstep_input_timeout_s: 1.0  # wall seconds a tick waits for its lockstep inputs before it runs anyway
