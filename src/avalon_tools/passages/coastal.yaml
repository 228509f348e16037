# Coastal passage round Pointe du Raz (Brittany): from the Baie de Douarnenez out west,
# south through the Raz de Sein and south-east to off Penmarc'h, about 50 NM with the
# headland in the way of the straight line. A steady 14 kn north-north-easterly.
name: coastal
description: >-
  Douarnenez bay to off Penmarc'h round Pointe du Raz, ~50 NM, 14 kn from 020 deg, no current.
start_time: "2024-06-01T06:00:00"
start: {lat_deg: 48.14, lon_deg: -4.34, heading_deg: 270.0, speed_kn: 2.0, sail_deg: 60.0}
destination: {name: Penmarch, lat_deg: 47.72, lon_deg: -4.22, radius_m: 200.0}
weather:
  field: {type: uniform, wind_u: -2.394, wind_v: -6.578}   # 7 m/s from 020 deg
  grid: {lat_deg: [47.3, 48.6], lon_deg: [-5.4, -3.8], step_deg: 0.05}
  hours: 36
  gusts: {speed_std_kn: 1.0, speed_tau_s: 8.0, dir_std_deg: 4.0, dir_tau_s: 40.0}
  waves: {height_m: 0.5, period_s: 3.5, towards_deg: 200.0}
router:
  # the stack sails at 0.944 of the model's polar (speed through the water against the polar at
  # the true wind it met, first 10 h of the offshore passage in 1 m waves: docs/benchmarks.md)
  speed_factor: [0.944]
  step_s: 900.0
  clearance_m: 1000.0
  waypoint_radius_m: 300.0
  replan_offtrack_m: 1500.0
  replan_period_s: 10800.0
seed: 3
max_hours: 20.0
