description: Simulator in accelerated lockstep with the whole stack (what `avalon sim` runs).
use_sim_time: true
restart: {max_restarts: 5, backoff_initial_s: 0.5, backoff_max_s: 8.0}
nodes:
  - name: simulator
    package: avalon_sim
    executable: simulator
    respawn: false                 # a restarted simulator would restart the scenario
    parameters:
      scenario: default
      mode: lockstep
      # wait for every node's answer before the next period: the sailor's command and the
      # health monitor's tick each period, the navigator (5 Hz), avoidance (1 Hz) and skipper (5 Hz)
      # once per their own period (topic@P, P = 1 / the node's rate). Then no node falls
      # behind the accelerated clock and a run gives the same result on a loaded machine.
      lockstep_topics: [control/actuators, health/status, nav/heading_cmd@0.2, avoidance/status@1.0,
                        mission/status@0.2]
  # lockstep_inputs: what a node takes from the other lockstep nodes. A tick at t_k uses
  # their messages up to t_k-1 (those the simulator waited for) and waits for them, so a
  # message that reaches the simulator before this node cannot change the run.
  # the weather router joins with `avalon sim --passage NAME` (the passage's forecast and
  # destination; the simulator then stops publishing its own route): without a passage two
  # nodes would publish mission/route
  - name: skipper
    package: avalon_nav
    executable: skipper
    parameters:
      status_rate_hz: 5.0          # under sim time a waypoint switch goes out with the next tick
      lockstep_inputs: [nav/heading_cmd@0.2]
  - name: navigator
    package: avalon_nav
    executable: navigator
    parameters:
      lockstep_inputs: [avoidance/status@1.0, health/status]
  - name: avoidance
    package: avalon_nav
    executable: avoidance
    parameters:
      lockstep_inputs: [nav/heading_cmd@0.2]
  - name: sailor
    package: avalon_control
    executable: sailor
    parameters:
      lockstep_inputs: [nav/heading_cmd@0.2, health/status]
  - name: health_monitor
    package: avalon_health
    executable: health_monitor
    parameters:
      expected_nodes: [simulator, skipper, navigator, avoidance, sailor]
      lockstep_inputs: [control/actuators]
