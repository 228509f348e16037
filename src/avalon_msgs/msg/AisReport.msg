# One decoded AIS position or static-data message (ITU-R M.1371). Not available = NaN.
std_msgs/Header header                # stamp of reception; frame_id "earth"

uint8 CLASS_A=0
uint8 CLASS_B=1

uint8 NAV_UNDER_WAY_ENGINE=0
uint8 NAV_AT_ANCHOR=1
uint8 NAV_NOT_UNDER_COMMAND=2
uint8 NAV_RESTRICTED_MANOEUVRABILITY=3
uint8 NAV_CONSTRAINED_BY_DRAUGHT=4
uint8 NAV_MOORED=5
uint8 NAV_AGROUND=6
uint8 NAV_FISHING=7
uint8 NAV_UNDER_WAY_SAILING=8
uint8 NAV_NOT_DEFINED=15

uint32 mmsi                           # Maritime Mobile Service Identity, 9 digits
uint8 msg_type                        # AIS message type: 1, 2, 3, 5, 18, 19 or 24
uint8 ais_class                       # CLASS_A or CLASS_B
bool own_ship                         # true for !AIVDO (our own transponder); never a contact
bool has_position                     # true when latitude/longitude/sog/cog are from this message

float64 latitude                      # deg WGS84, [-90, 90]; NaN not available
float64 longitude                     # deg WGS84, [-180, 180]; NaN not available
float64 sog                           # m/s speed over ground, [0, 52.6]; NaN not available
float64 cog                           # rad, [0, 2pi) compass course over ground; NaN not available
float64 heading                       # rad, [0, 2pi) compass true heading; NaN not available
float64 rot                           # rad/s rate of turn, + = to starboard; NaN not available
uint8 nav_status                      # one of NAV_*, 0..15
bool position_accuracy                # true = high (< 10 m)

string name                           # vessel name, "" unknown
string callsign                       # call sign, "" unknown
uint8 ship_type                       # ITU ship and cargo type 0..99, 0 = not available
float64 length                        # m, bow to stern; NaN not available
float64 beam                          # m, port to starboard; NaN not available
float64 dim_to_bow                    # m, antenna to bow; NaN not available
float64 dim_to_stern                  # m, antenna to stern; NaN not available
float64 dim_to_port                   # m, antenna to port side; NaN not available
float64 dim_to_starboard              # m, antenna to starboard side; NaN not available
