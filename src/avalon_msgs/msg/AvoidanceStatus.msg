# Collision avoidance output (thesis ch. 5).
std_msgs/Header header                # frame_id "map"

bool active                           # true: the navigator steers for the evasive waypoint
bool all_blocked                      # true: every sailable heading is inside the VO; heading maximises CPA
float64 heading                       # rad, [0, 2pi) compass evasive heading; NaN when inactive
float64 evasive_x                     # m, local north of the evasive waypoint NP (fig. 38); NaN when inactive
float64 evasive_y                     # m, local east of NP; NaN when inactive
float64 evasive_latitude              # deg WGS84 of NP; NaN when inactive
float64 evasive_longitude             # deg WGS84 of NP; NaN when inactive
float64 min_cpa                       # m, smallest predicted CPA over contacts on the chosen heading; NaN none
string reason                         # why active/inactive, e.g. "head-on 244123000: starboard turn"
uint32 contacts_dropped_implausible   # count since start of reports rejected by the plausibility filter
avalon_msgs/Contact[] contacts        # tracked contacts
