# The `avalon evaluate` suites as a campaign (the 4-mark course and the kinematic encounter
# Monte Carlo stay in `avalon evaluate`): a dead-upwind leg, the 600 m reach of the
# evaluation scenario with each fault kind at 120 s, and nominal reaches for false alarms.
name: suites
seed: 1
families:
  - name: upwind_leg
    runs: 3
    params: {twa_deg: 0.0, leg_m: 2000.0, wind_kn: 12.0, waves_m: 0.5, duration_factor: 2.0}
  - name: faults
    runs: 2
    grid: {fault: [gps_zero, gps_random_walk, gps_freeze, imu_freeze, wind_freeze, rudder_blocked]}
    params: {twa_deg: 90.0, leg_m: 600.0, wind_kn: 12.0, waves_m: 0.5, fault_time_s: 120.0}
  - name: nominal
    runs: 4
    params: {twa_deg: {uniform: [45, 180]}, leg_m: 600.0, wind_kn: {uniform: [6, 20]}, waves_m: 0.5}
