# The default mission, shortened for the end-to-end test: two reaching legs, one crossing
# AIS ship, a GPS freeze. Same boat, wind, sea and sensors as default.yaml.
name: default_short
description: Two-mark reach out and back, 12 kn westerly, a crossing cargo ship, a GPS freeze.

origin: {lat_deg: 46.5, lon_deg: -4.0}
start: {x_m: 0.0, y_m: 0.0, heading_deg: 0.0, speed_kn: 2.0, sail_deg: 60.0}
boat: {}

environment:
  wind:
    speed_kn: 12.0
    from_deg: 270.0
    gusts: {speed_std_kn: 1.5, speed_tau_s: 8.0, dir_std_deg: 5.0, dir_tau_s: 40.0}
  current: {speed_kn: 0.4, towards_deg: 180.0}
  waves: {height_m: 0.6, period_s: 3.5, towards_deg: 90.0}

sensors:
  gps: {fix_rate_hz: 5.0, vel_rate_hz: 5.0, pos_noise_m: 1.0, pos_bias_m: 1.5, pos_bias_tau_s: 300.0,
        vel_noise_mps: 0.05}
  imu: {rate_hz: 10.0, heading_noise_deg: 0.5, heading_bias_deg: 1.0, roll_noise_deg: 0.3,
        pitch_noise_deg: 0.3, yaw_rate_noise_deg_s: 0.3, yaw_rate_bias_deg_s: 0.05,
        accel_noise_mps2: 0.05}
  wind: {rate_hz: 4.0, angle_noise_deg: 3.0, angle_bias_deg: 2.0, speed_noise_mps: 0.2,
         speed_gain: 1.03}
  actuators: {rate_hz: 10.0, angle_noise_deg: 0.2}

servos:
  rudder: {tau_s: 0.1, rate_deg_s: 60.0}
  sail: {tau_s: 0.3, rate_deg_s: 20.0}

traffic:
  ships:
    - mmsi: 227123450
      name: ARMOR TRADER
      class: A
      ship_type: 70
      length_m: 120.0
      beam_m: 18.0
      course_deg: 90.0
      speed_kn: 12.0
      passes_through: {x_m: 200.0, y_m: 0.0, t_s: 70.0}   # across the first leg ahead of the boat

faults:
  - {kind: freeze, target: gps, start_s: 100.0, duration_s: 20.0}

route:
  name: out and back
  radius_m: 15.0
  waypoints:
    - {name: M1, x_m: 350.0, y_m: 0.0}
    - {name: M2, x_m: 0.0, y_m: 0.0}

sim:
  physics_dt_s: 0.02
  control_period_s: 0.1
  integrator: thesis
  seed: 1
  duration_s: 600.0
