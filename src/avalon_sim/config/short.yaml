# Short scenario for tests: 60 s beam reach, mild gusts, one class A ship, one waypoint.
name: short
origin: {lat_deg: 46.5, lon_deg: -4.0}
start: {heading_deg: 0.0, speed_kn: 2.0, sail_deg: 70.0}
environment:
  wind:
    speed_kn: 10.0
    from_deg: 270.0
    gusts: {speed_std_kn: 1.0, speed_tau_s: 8.0, dir_std_deg: 3.0, dir_tau_s: 30.0}
  current: {speed_kn: 0.3, towards_deg: 180.0}
  waves: {height_m: 0.3, period_s: 3.0, towards_deg: 90.0}
traffic:
  ships:
    - {mmsi: 227000001, name: TEST SHIP, class: A, ship_type: 70, length_m: 80.0, beam_m: 12.0,
       course_deg: 90.0, speed_kn: 10.0, start: {x_m: 200.0, y_m: -400.0}}
route:
  radius_m: 10.0
  waypoints:
    - {x_m: 300.0, y_m: 0.0}
sim: {physics_dt_s: 0.02, control_period_s: 0.1, integrator: thesis, seed: 7, duration_s: 60.0}
