# A mission route for the skipper.
std_msgs/Header header                # frame_id "map"

string name                           # mission name
float64 origin_latitude               # deg WGS84: origin of the local NED plane; NaN = first waypoint
float64 origin_longitude              # deg WGS84; NaN = first waypoint
bool loop                             # true: after the last mark start again at the first
bool hold_at_end                      # true: station-keep at the last mark when done
avalon_msgs/Waypoint[] waypoints      # at least one
