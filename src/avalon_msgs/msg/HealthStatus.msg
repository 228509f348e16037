# Compact health summary that sailor and navigator act on.
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

uint8 LEVEL_OK=0                      # same values as diagnostic_msgs/DiagnosticStatus
uint8 LEVEL_WARN=1
uint8 LEVEL_ERROR=2
uint8 LEVEL_STALE=3

uint8 FAILSAFE_NONE=0
uint8 FAILSAFE_GPS_DEAD_RECKONING=1   # GPS fault: hold the last good course by dead reckoning
uint8 FAILSAFE_IMU_COG_HEADING=2      # IMU fault: heading from GPS course over ground
uint8 FAILSAFE_WIND_LAST_GOOD=3       # wind fault: last good true wind, wider tack margins
uint8 FAILSAFE_SAFE_SAIL=4            # several faults or a dead node: heave-to, rudder centred

uint8 RUDDER_LEFT=0
uint8 RUDDER_RIGHT=1

uint8 level                           # worst level, one of LEVEL_*
uint8 failsafe                        # one of FAILSAFE_*
avalon_msgs/SensorHealth[] sensors    # one entry per monitored sensor stream (gps, imu, wind, ...)
avalon_msgs/NodeHealth[] nodes        # one entry per node seen on heartbeat

bool unstable                         # yaw-rate residual e_SI (eq. 28) above its threshold, or a steering limit cycle
bool limit_cycle                      # the rudder feeds a periodic yaw oscillation (an oscillating controller, thesis 4.2)
float64 yaw_rate_residual             # rad/s, e_SI over the window; NaN unknown

bool rudder_blocked                   # one rudder does not follow its command
uint8 blocked_rudder                  # RUDDER_LEFT or RUDDER_RIGHT when rudder_blocked
float64 blocked_rudder_angle          # rad, estimated angle of the blocked rudder; NaN none

float64 dead_reckoning_latitude       # deg WGS84, position estimate while GPS is faulty; NaN otherwise
float64 dead_reckoning_longitude      # deg WGS84; NaN otherwise
float64 last_good_true_wind_direction # rad, [0, 2pi) compass, while wind is faulty; NaN otherwise
float64 last_good_true_wind_speed     # m/s, while wind is faulty; NaN otherwise
string last_event                     # last fail-safe transition, "" none
