# router: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_nav router --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    # forecast_files: []  (not settable in a params file) GRIB 1/2 forecast files (run-time change = load them)
    persist: false  # hold a single-step forecast constant in time
    # destination_latitude: .nan  (not settable in a params file) deg WGS84 of the destination (NaN = from mission/passage)
    # destination_longitude: .nan  (not settable in a params file) deg WGS84 of the destination (NaN = from mission/passage)
    destination_radius_m: 200.0  # m, arrival circle of the destination
    destination_name: "destination"  # name of the destination mark
    replan_offtrack_m: 2000.0  # m off the planned track that replans
    replan_period_s: 21600.0  # s between periodic replans
    step_s: 3600.0  # s, isochrone time step (read-only: the router's isochrone set-up is built when the node starts)
    heading_step_deg: 5.0  # deg, heading resolution (read-only: the router's isochrone set-up is built when the node starts)
    tack_penalty_s: 60.0  # s lost per tack or gybe (read-only: the router's isochrone set-up is built when the node starts)
    speed_factor: [1.0]  # the polar's speeds are multiplied by this (one value, or one per speed_factor_twa_deg) (read-only: the router's isochrone set-up is built when the node starts)
    speed_factor_twa_deg: [90.0]  # deg |TWA| of the speed_factor values (linear between, held beyond; unused for one value) (read-only: the router's isochrone set-up is built when the node starts)
    max_tws_mps: 25.0  # m/s, strongest true wind routed through (read-only: the router's isochrone set-up is built when the node starts)
    clearance_m: 1000.0  # m, closest a leg may come to land (read-only: the router's isochrone set-up is built when the node starts)
    waypoint_radius_m: 300.0  # m, radius of the route's marks (read-only: the router's isochrone set-up is built when the node starts)
    check_period_s: 10.0  # s between looks at the boat's position (read-only: the position check's timer is made at start-up)
    clock_epoch: ""  # ISO 8601 UTC of clock zero ('' = clock is UTC) (read-only: the clock's epoch is fixed at start-up)
    boat_params: ""  # boat parameter YAML for the polar ('' = defaults) (read-only: the boat model is loaded at start-up)
    polar_file: ""  # polar CSV (qtVlm layout, e.g. from avalon polar --from-log) to plan with ('' = the model's) (read-only: the router's isochrone set-up is built when the node starts)
