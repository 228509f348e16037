# Skipper's mission progress. Published latched.
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

uint8 STATE_IDLE=0                    # no route
uint8 STATE_SAILING=1                 # heading for a mark
uint8 STATE_HOLDING=2                 # station-keeping at the final mark
uint8 STATE_DONE=3                    # route completed, no hold
uint8 state                           # one of STATE_*

string mission_name                   # name of the active route
uint32 waypoint_index                 # index of the current mark, 0-based
uint32 waypoint_count                 # number of marks in the route
string waypoint_name                  # name of the current mark
float64 distance                      # m to the current mark, >= 0; NaN unknown
float64 bearing                       # rad, [0, 2pi) compass bearing to the current mark; NaN unknown
float64 eta                           # s, estimated time to the current mark from the polar; NaN unknown
float64 distance_to_go                # m along the remaining legs, >= 0; NaN unknown
uint32 marks_reached                  # number of marks passed so far (counts laps)
string message                        # last problem, e.g. why a new route was rejected; "" none
