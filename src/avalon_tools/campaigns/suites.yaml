# The `avalon evaluate` suites as a campaign: a dead-upwind leg, the default 4-mark course
# without traffic or faults, the 600 m reach of the evaluation scenario with each fault kind
# at 120 s, nominal reaches for false alarms, and the kinematic avoidance Monte Carlo (5 x
# 100 seeded encounters at 12 kn).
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
  - name: course
    runs: 2
    params: {course: default}
  - name: encounters
    runs: 5
    params: {kind: encounters, encounters: 100, wind_kn: 12.0}
