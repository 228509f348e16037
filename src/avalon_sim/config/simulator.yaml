# simulator: every parameter at its default (the node's declarations; a test checks
# this file against them). ROS 2 format; '/**' applies under any namespace and node name.
# Use: ros2 run avalon_sim simulator --ros-args --params-file <a copy of this file>
# ('read-only' parameters take effect at start-up only; the others also change live).
/**:
  ros__parameters:
    scenario: "default"  # scenario YAML path or shipped name (config/<name>.yaml) (read-only: the scenario is loaded at start-up; another scenario is another run)
    seed: -1  # random seed; -1 = the scenario's (read-only: the run's random streams are seeded at start-up)
    mode: "realtime"  # realtime | time_factor | lockstep
    time_factor: 1.0  # sim s per wall s in time_factor mode
    lockstep_topics: ["control/actuators"]  # topics that must answer each period in lockstep; 'topic@P' for a node running every P s (read-only: the lockstep subscriptions are made at start-up)
    lockstep_timeout_s: 1.0  # wall s to wait for the lockstep topics
    lockstep_start_timeout_s: 10.0  # wall s to wait for lockstep participants at start
    lockstep_start_settle_s: 0.5  # wall s to keep publishing /clock 0 after every participant has matched, before the first period (the remote ends finish matching)
    duration_s: 0.0  # sim s to run; 0 = the scenario's duration
    exit_at_end: false  # shut the node down when the run ends
    max_burst_periods: 50  # paced modes: most periods one late callback catches up; beyond that the pace re-anchors (the run goes slower)
    publish_route: true  # publish the scenario route on mission/route (read-only: the route is latched once, at start-up)
