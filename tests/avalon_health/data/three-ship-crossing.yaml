# Three ships converge on a boat reaching north in 12 kn from the west: one ahead on the
# same course (overtaken), one crossing from starboard, one closing from the north-east.
# No fault is injected: the avoidance manoeuvre must not raise any health flag.
name: three-ship-crossing
origin: {lat_deg: 46.5, lon_deg: -4.0}
start: {x_m: -1200.0, y_m: 0.0, heading_deg: 0.0, speed_kn: 5.0, sail_deg: 60.0}
environment:
  wind: {speed_kn: 12.0, from_deg: 270.0}
  current: {speed_kn: 0.0, towards_deg: 0.0}
  waves: {height_m: 0.3, period_s: 3.0, towards_deg: 90.0}
traffic:
  ships:
  - {mmsi: 211000001, name: SHIP 1, class: A, ship_type: 70, length_m: 40.0, beam_m: 8.0, course_deg: 0.0, speed_kn: 3.5, start: {x_m: -840.0, y_m: 0.0}}
  - {mmsi: 211000002, name: SHIP 2, class: A, ship_type: 70, length_m: 40.0, beam_m: 8.0, course_deg: 270.0, speed_kn: 5.0, start: {x_m: 0.0, y_m: 1200.0}}
  - {mmsi: 211000003, name: SHIP 3, class: A, ship_type: 70, length_m: 40.0, beam_m: 8.0, course_deg: 315.0, speed_kn: 5.0, start: {x_m: -848.6, y_m: 848.6}}
route:
  name: through
  radius_m: 20.0
  waypoints:
  - {name: END, x_m: 1200.0, y_m: 0.0}
sim: {physics_dt_s: 0.02, control_period_s: 0.1, integrator: thesis, seed: 15, duration_s: 1866.25}
