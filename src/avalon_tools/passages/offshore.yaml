# Offshore passage of about 300 NM due east at 45 N across a moving low and its cold front.
# The background wind is a 6 m/s easterly (a beat on the direct line) and the low sits
# across the line: round its south side the boat runs and reaches in its westerlies.
name: offshore
description: >-
  45 N 30 W to 45 N 23 W, ~300 NM, across an analytic low (16 m/s at 200 km) moving NE, easterly background.
start_time: "2024-06-01T06:00:00"
start: {lat_deg: 45.0, lon_deg: -30.0, heading_deg: 90.0, speed_kn: 2.0, sail_deg: 60.0}
destination: {name: Arrival, lat_deg: 45.0, lon_deg: -23.0, radius_m: 500.0}
weather:
  field:
    type: moving_low
    lat0_deg: 45.2
    lon0_deg: -27.0
    move_east_mps: 1.0
    move_north_mps: 0.5
    vmax_mps: 16.0
    rmax_m: 200000.0
    bg_u: -6.0
    bg_v: 0.0
  grid: {lat_deg: [41.0, 49.0], lon_deg: [-33.0, -20.0], step_deg: 0.25}
  hours: 120
  gusts: {speed_std_kn: 1.0, speed_tau_s: 8.0, dir_std_deg: 4.0, dir_tau_s: 40.0}
  waves: {height_m: 1.0, period_s: 5.0, towards_deg: 90.0}
router:
  # the stack sails at 0.944 of the model's polar (speed through the water against the polar at
  # the true wind it met, first 10 h of the offshore passage in 1 m waves: docs/benchmarks.md)
  speed_factor: [0.944]
  step_s: 3600.0
  clearance_m: 1000.0
  waypoint_radius_m: 1000.0
  replan_offtrack_m: 5000.0
  replan_period_s: 21600.0
seed: 3
max_hours: 120.0
