# Default mission for the main job: a 4-mark course in open water off Brittany.
# Units are in the key names (_deg, _m, _s, _kn or _mps). x = north, y = east (m) from origin.
# Wind ~12 kn from the west with gusts and a late veer, a weak south-going current, a short
# wind sea; two AIS ships (a cargo ship crossing leg 1, a yacht meeting the boat head-on on
# leg 3) and a 30 s GPS freeze on the upwind leg.
name: default
description: >-
  Four-mark course: reach north, beat west, reach south, run east back to the start;
  12 kn westerly with gusts, current, waves, AIS crossing and head-on traffic, GPS freeze.

origin: {lat_deg: 46.5, lon_deg: -4.0}

start:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 0.0          # north: beam reach, wind from port (west)
  speed_kn: 1.0
  sail_deg: 60.0            # boom out to starboard (leeward)

boat: {}                    # avalon_common's default AVALON parameters; add overrides: {...}

environment:
  wind:
    speed_kn: 12.0
    from_deg: 270.0
    gusts: {speed_std_kn: 1.5, speed_tau_s: 8.0, dir_std_deg: 5.0, dir_tau_s: 40.0}
    shifts:
      - {t_s: 1000.0, dir_delta_deg: 15.0, ramp_s: 120.0}   # veer to 285 deg over 2 min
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
  rudder: {tau_s: 0.1, rate_deg_s: 60.0}     # travel: the boat's rudder limit
  sail: {tau_s: 0.3, rate_deg_s: 20.0}

traffic:
  loss_probability: 0.05
  ships:
    - mmsi: 227123450
      name: ARMOR TRADER
      class: A
      ship_type: 70            # cargo
      length_m: 120.0
      beam_m: 18.0
      course_deg: 90.0
      speed_kn: 12.0
      passes_through: {x_m: 300.0, y_m: 0.0, t_s: 130.0}   # across leg 1 ahead of the boat
      changes:
        - {t_s: 400.0, course_deg: 60.0, turn_rate_deg_s: 1.0}
    - mmsi: 227987650
      name: KER VIAN
      class: B
      ship_type: 36            # sailing vessel
      length_m: 11.0
      beam_m: 3.6
      course_deg: 0.0
      speed_kn: 6.0
      passes_through: {x_m: 300.0, y_m: -500.0, t_s: 890.0}  # head-on on leg 3

faults:
  - {kind: freeze, target: gps, start_s: 600.0, duration_s: 30.0}

route:
  name: four-mark course
  radius_m: 15.0
  waypoints:
    - {name: M1, x_m: 600.0, y_m: 0.0}
    - {name: M2, x_m: 600.0, y_m: -500.0}
    - {name: M3, x_m: 0.0, y_m: -500.0}
    - {name: M4, x_m: 0.0, y_m: 0.0}

sim:
  physics_dt_s: 0.02        # 50 Hz
  control_period_s: 0.1     # 10 Hz sailor
  integrator: thesis        # or rk4
  seed: 1
  duration_s: 1800.0
