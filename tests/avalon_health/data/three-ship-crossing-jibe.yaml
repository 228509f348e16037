# The three-ship crossing (three-ship-crossing.yaml) shortened to its avoidance manoeuvre:
# the boat and the ships where the lockstep ROS run of that scenario had them at 550 s
# (boat close-hauled on port tack, 2.1 m/s, keeping clear of SHIP 1 and SHIP 3), 40 s.
# The stack jibes away at once and settles on its new heading while the smoothed course
# over ground is still turning onto it: the moment a false IMU freeze used to show.
name: three-ship-crossing-jibe
origin: {lat_deg: 46.5, lon_deg: -4.0}
start: {x_m: 137.6, y_m: -264.0, heading_deg: 315.6, speed_mps: 2.14, sail_deg: 15.8}
environment:
  wind: {speed_kn: 12.0, from_deg: 270.0}
  current: {speed_kn: 0.0, towards_deg: 0.0}
  waves: {height_m: 0.3, period_s: 3.0, towards_deg: 90.0}
traffic:
  ships:
  - {mmsi: 211000001, name: SHIP 1, class: A, ship_type: 70, length_m: 40.0, beam_m: 8.0, course_deg: 0.0, speed_kn: 3.5, start: {x_m: 150.3, y_m: 0.0}}
  - {mmsi: 211000002, name: SHIP 2, class: A, ship_type: 70, length_m: 40.0, beam_m: 8.0, course_deg: 270.0, speed_kn: 5.0, start: {x_m: 0.0, y_m: -214.7}}
  - {mmsi: 211000003, name: SHIP 3, class: A, ship_type: 70, length_m: 40.0, beam_m: 8.0, course_deg: 315.0, speed_kn: 5.0, start: {x_m: 151.8, y_m: -151.8}}
route:
  name: through
  radius_m: 20.0
  waypoints:
  - {name: END, x_m: 1200.0, y_m: 0.0}
sim: {physics_dt_s: 0.02, control_period_s: 0.1, integrator: thesis, seed: 1, duration_s: 40.0}
