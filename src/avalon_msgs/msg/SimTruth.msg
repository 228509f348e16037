# Simulator ground truth for one physics step (thesis eq. 13-16), forces in the body frame.
std_msgs/Header header                # stamp = sim time; frame_id "map"

uint64 step                           # physics step counter since start
float64 x                             # m, local north
float64 y                             # m, local east
float64 latitude                      # deg WGS84
float64 longitude                     # deg WGS84
float64 heading                       # rad, [0, 2pi) compass
float64 u                             # m/s, surge velocity through the water (body x)
float64 v                             # m/s, sway velocity through the water (body y, + starboard)
float64 yaw_rate                      # rad/s, + = to starboard
float64 heel                          # rad, + = starboard side down
float64 sog                           # m/s, speed over ground
float64 cog                           # rad, [0, 2pi) compass course over ground

float64 rudder_left                   # rad, actual angle
float64 rudder_right                  # rad, actual angle
float64 sail                          # rad, actual boom angle

# Force breakdown, each [X (N, surge), Y (N, sway + starboard), N (N m, yaw + starboard)]
float64[3] force_sail                 # [N, N, N m] sail (eq. 3-6, N_s from the centre of effort)
float64[3] force_rudder_left          # [N, N, N m] left rudder (eq. 7-9)
float64[3] force_rudder_right         # [N, N, N m] right rudder (eq. 7-9)
float64[3] force_damping              # [N, N, N m] hull and keel damping (eq. 10)
float64[3] force_current              # [N, N, N m] current terms
float64[3] force_wind                 # [N, N, N m] wind on the hull
float64[3] force_waves                # [N, N, N m] regular waves (eq. 11-12)
float64[3] force_total                # [N, N, N m] sum (eq. 14)

float64 true_wind_speed               # m/s
float64 true_wind_direction           # rad, [0, 2pi) compass, wind comes FROM
float64 apparent_wind_speed           # m/s
float64 apparent_wind_angle           # rad, (-pi, pi], + = from starboard
float64 alpha_sail                    # rad, sail angle of attack
float64 current_speed                 # m/s
float64 current_direction             # rad, [0, 2pi) compass, current flows TOWARDS
float64 wave_height                   # m, crest to trough
float64 wave_period                   # s; 0 = no waves
float64 wave_direction                # rad, [0, 2pi) compass, waves travel TOWARDS

uint32 lockstep_timeouts              # control periods advanced without the sailor's command
float64 real_time_factor              # sim seconds per wall second over the last second

# True state of the scenario's AIS ships (parallel arrays, one entry per ship), for scoring
uint32[] ship_mmsi                    # Maritime Mobile Service Identity of each ship
float64[] ship_x                      # m, local north of each ship
float64[] ship_y                      # m, local east of each ship
float64[] ship_course                 # rad, [0, 2pi) compass course over ground of each ship
float64[] ship_speed                  # m/s, speed over ground of each ship
