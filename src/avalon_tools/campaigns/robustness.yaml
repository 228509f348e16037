# The robustness campaign: legs at every angle to the wind (upwind beats, reaches, runs,
# out and back), true wind 4-25 kn with gusts, waves 0-2.5 m, current, 0-5 ships in random
# COLREG geometries, one fault of each kind at a random time, boat parameters +-10 %.
name: robustness
seed: 2026
families:
  - name: legs
    runs: 250
    grid: {twa_deg: [30, 90, 150, 180]}
    params:
      leg_m: {uniform: [150, 300]}
      wind_kn: {uniform: [4, 25]}
      wind_from_deg: {uniform: [0, 360]}
      gust_kn: {uniform: [0, 3]}
      waves_m: {uniform: [0, 2.5]}
      wave_towards_deg: {uniform: [0, 360]}
      current_kn: {uniform: [0, 1.5]}
      current_towards_deg: {uniform: [0, 360]}
      ships: {integers: [0, 5]}
      fault: {choice: [none, gps_freeze, gps_zero, gps_random_walk, gps_dropout, imu_freeze,
                       imu_random_walk, wind_freeze, wind_zero, rudder_blocked]}
      fault_time_s: {uniform: [10, 60]}
      mass_scale: {uniform: [0.9, 1.1]}
      sail_area_scale: {uniform: [0.9, 1.1]}
      rudder_area_scale: {uniform: [0.9, 1.1]}
      damping_scale: {uniform: [0.9, 1.1]}
      duration_factor: 3.0
