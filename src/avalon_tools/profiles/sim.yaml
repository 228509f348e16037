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
      # wait for the sailor's command and the health monitor's tick each period, so no
      # node falls behind the accelerated clock (a lagging monitor would see stale sensors)
      lockstep_topics: [control/actuators, health/status]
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
      expected_nodes: [simulator, skipper, navigator, avoidance, sailor]
