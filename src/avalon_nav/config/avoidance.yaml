# avoidance: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_nav avoidance --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    rate_hz: 1.0  # decision rate, Hz
    # origin_latitude: .nan  (not settable in a params file) deg, map origin (NaN = from mission/route) (read-only: the map origin is fixed at start-up)
    # origin_longitude: .nan  (not settable in a params file) deg, map origin (NaN = from mission/route) (read-only: the map origin is fixed at start-up)
    own_mmsi: 0  # our MMSI (0 = learn it from ais/own_ship)
    boat_params: ""  # boat parameter YAML for the polar ('' = defaults) (read-only: the boat model is loaded at start-up)
    own_radius_m: 3.0  # own boat radius, m
    safety_margin_m: 30.0  # distance kept beyond both hulls, m
    selection_margin: 1.25  # evasive velocity should clear R times this
    clear_margin: 1.4  # the route must clear R times this to end avoidance
    horizon_s: 0.0  # time horizon T_h, s (0 = derived from the dynamics)
    turn_rate_rad_s: 0.15  # boat's maximum turn rate for T_h, rad/s
    heading_step_rad: 0.05235987755982989  # candidate heading resolution, rad
    max_speed_mps: 25.722222222222225  # plausibility: fastest believable contact, m/s
    own_echo_radius_m: 10.0  # a contact this close to us is our own echo, m
    max_range_m: 100000.0  # contacts farther than this are implausible, m
    timeout_factor: 3.0  # drop a contact after this many expected report intervals
    min_timeout_s: 30.0  # ... but not before this, s
    # lockstep_inputs: []  (not settable in a params file) inputs from other lockstep nodes a tick at t_k takes only up to t_k-1, waiting for them ('topic' = every period, 'topic@P' = a node ticking every P s); unset = none (not in a lockstep simulation) (read-only: the gated subscriptions are made at start-up)
    lockstep_input_timeout_s: 1.0  # wall seconds a tick waits for its lockstep inputs before it runs anyway
