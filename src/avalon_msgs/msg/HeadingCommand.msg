# Navigator's output: the heading the sailor should steer.
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

uint8 POINT_OF_SAIL_IN_IRONS=0
uint8 POINT_OF_SAIL_CLOSE_HAULED=1
uint8 POINT_OF_SAIL_BEAM_REACH=2
uint8 POINT_OF_SAIL_BROAD_REACH=3
uint8 POINT_OF_SAIL_RUNNING=4

uint8 MANEUVER_NONE=0
uint8 MANEUVER_TACK=1
uint8 MANEUVER_JIBE=2
uint8 MANEUVER_RECOVER_IRONS=3
uint8 MANEUVER_HOLD=4                 # station-keeping / heave-to at a mark

int8 TACK_PORT=-1                     # wind from port
int8 TACK_STARBOARD=1                 # wind from starboard

float64 heading                       # rad, [0, 2pi) compass desired heading
uint8 point_of_sail                   # one of POINT_OF_SAIL_* for the desired heading
uint8 maneuver                        # one of MANEUVER_*
int8 tack                             # TACK_PORT or TACK_STARBOARD for the desired heading
bool avoidance_active                 # true: heading aims at the avoidance's evasive waypoint
float64 target_x                      # m, local north of what we steer for; NaN none
float64 target_y                      # m, local east of what we steer for; NaN none
float64 cross_track_error             # m, + = right of the leg; NaN none
float64 true_wind_direction           # rad, [0, 2pi) compass, filtered estimate; NaN unknown
float64 true_wind_speed               # m/s, filtered estimate; NaN unknown
uint8 failsafe                        # avalon_msgs/HealthStatus FAILSAFE_* the navigator acts under
