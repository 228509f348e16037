# Health of one sensor stream (thesis 4.4).
uint8 FAULT_JUMP=1                    # bit: sample outside the reachable region (fig. 28)
uint8 FAULT_FREEZE=2                  # bit: samples stuck in a small circle while moving (fig. 29)
uint8 FAULT_ZERO=4                    # bit: exact zero output
uint8 FAULT_STALE=8                   # bit: no message for k periods
uint8 FAULT_INVALID=16                # bit: NaN / invalid data for longer than a window

string name                           # "gps", "imu", "wind", ...
uint8 level                           # avalon_msgs/HealthStatus LEVEL_*
uint8 faults                          # bitmask of FAULT_*
float64 residual                      # weighted residual R_s (eq. 40), dimensionless, >= 0
float64 age                           # s since the last sample, >= 0; NaN never seen
float64 fault_since                   # s (ROS time) when the current fault was detected; NaN none
