# Weather router's plan and why it last replanned. Published latched, on each plan and periodically.
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

uint8 STATE_IDLE=0                    # no destination or no forecast yet
uint8 STATE_ROUTING=1                 # following a computed route
uint8 STATE_FAILED=2                  # the last routing failed (see message); the previous route stays
uint8 STATE_ARRIVED=3                 # within the destination's radius
uint8 state                           # one of STATE_*

string destination_name               # the destination mark's name
float64 destination_latitude          # deg WGS84; NaN none
float64 destination_longitude         # deg WGS84; NaN none
float64 eta                           # s since the epoch (POSIX) at the destination by the plan; NaN unknown
float64 distance_remaining            # m along the planned track from the boat; NaN unknown
float64 cross_track                   # m from the planned track, >= 0; NaN unknown
float64 next_replan                   # s since the epoch (POSIX) of the next periodic replan; NaN none
string last_replan_reason             # "first plan", "new forecast", "off track 2.3 km", "period"; "" none
uint32 replans                        # routes computed so far
uint32 waypoint_count                 # waypoints of the current route
string forecast                       # the loaded forecast, described; "" none
string message                        # last problem, e.g. why routing failed; "" none
