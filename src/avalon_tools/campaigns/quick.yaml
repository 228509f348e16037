# 20 short runs over every family of conditions, for CI: two legs of 120 m (upwind, reach),
# wind 4-25 kn, waves 0-2.5 m, up to 2 ships, a fault in most runs.
name: quick
seed: 1
families:
  - name: short_legs
    runs: 10
    grid: {twa_deg: [45, 100]}
    params:
      leg_m: 120.0
      wind_kn: {uniform: [4, 25]}
      gust_kn: {uniform: [0, 3]}
      waves_m: {uniform: [0, 2.5]}
      current_kn: {uniform: [0, 1]}
      current_towards_deg: {uniform: [0, 360]}
      ships: {integers: [0, 2]}
      fault: {choice: [none, gps_freeze, imu_freeze, rudder_blocked, wind_freeze]}
      fault_time_s: {uniform: [10, 30]}
      mass_scale: {uniform: [0.9, 1.1]}
      duration_factor: 2.0
