# skipper: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_nav skipper --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    mission_file: ""  # mission YAML loaded at start ('' = wait for mission/route) (read-only: read once at start-up; a new mission goes on mission/route (avalon mission load))
    # origin_latitude: .nan  (not settable in a params file) deg, map origin for a mission file (NaN = first mark) (read-only: the map origin of the start-up mission file)
    # origin_longitude: .nan  (not settable in a params file) deg, map origin for a mission file (NaN = first mark) (read-only: the map origin of the start-up mission file)
    loop: false  # loop the route (run-time change = loop on request)
    status_rate_hz: 1.0  # status/waypoint republish rate, Hz
    boat_params: ""  # boat parameter YAML for the polar ('' = defaults) (read-only: the boat model is loaded at start-up)
    # lockstep_inputs: []  (not settable in a params file) inputs from other lockstep nodes a tick at t_k takes only up to t_k-1, waiting for them ('topic' = every period, 'topic@P' = a node ticking every P s); unset = none (not in a lockstep simulation) (read-only: the gated subscriptions are made at start-up)
    lockstep_input_timeout_s: 1.0  # wall seconds a tick waits for its lockstep inputs before it runs anyway
