# One mark of the route, in geodetic and local NED coordinates.
std_msgs/Header header                # frame_id "map": local NED plane at the route's origin

string name                           # human-readable name, may be ""
uint32 index                          # position in the route, 0-based
float64 latitude                      # deg WGS84, [-90, 90]
float64 longitude                     # deg WGS84, [-180, 180]
float64 x                             # m, local north of the origin
float64 y                             # m, local east of the origin
float64 radius                        # m, > 0: reached when inside this circle
float64 leg_start_x                   # m, local north of where this leg starts (previous mark or start); NaN none
float64 leg_start_y                   # m, local east of where this leg starts; NaN none
bool hold                             # true: station-keep here (the final hold)
