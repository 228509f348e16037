# Sailor's internal state, for tuning (thesis ch. 4.3).
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

uint8 RUDDER_MODE_HEADING_PID=0       # old controller (ch. 3.2): heading error -> rudder
uint8 RUDDER_MODE_YAW_RATE_CASCADE=1  # new controller (ch. 4.3)

uint8 SOLVER_ROOT=0                   # root of eq. 22 found inside a monotonic bracket
uint8 SOLVER_MINIMUM=1                # no root (or low speed): angle minimising |f| (fig. 24)
uint8 SOLVER_SATURATED=2              # root outside the rudder limits: clamped
uint8 SOLVER_NONE=3                   # no inversion (heading_pid mode)

uint8 rudder_mode                     # one of RUDDER_MODE_*
float64 desired_heading               # rad, [0, 2pi) compass, after leeway correction
float64 heading                       # rad, [0, 2pi) compass, measured
float64 heading_error                 # rad, (-pi, pi], desired - measured
float64 desired_yaw_rate              # rad/s, + = to starboard (PID 1 output)
float64 yaw_rate                      # rad/s, measured
float64 desired_torque                # N m, desired total yaw moment N* (PID 2 output); NaN in heading_pid mode
uint8 solver_case                     # one of SOLVER_*
uint32 solver_iterations              # iterations of the root finder (brentq) or minimiser (minimize_scalar)
uint32 solver_evaluations             # evaluations of the torque function f, bracket sampling included
float64 solver_residual               # N m, f(rudder) - N* at the chosen angle
float64 rudder_left                   # rad, commanded
float64 rudder_right                  # rad, commanded
float64 sail                          # rad, commanded boom angle
float64 alpha_sail                    # rad, angle of attack the sail trim aims for
float64 apparent_wind_angle           # rad, (-pi, pi], + = from starboard
float64 leeway_correction             # rad, added to the desired heading (eq. 17); 0 when off
uint8 point_of_sail                   # avalon_msgs/HeadingCommand POINT_OF_SAIL_*
bool blocked_rudder_compensation      # true: one rudder is blocked and its torque is held constant (eq. 29)
float64 heading_lf                    # rad, [0, 2pi) compass, the wave filter's low-frequency heading the loops steer; NaN when the filter is off
float64 yaw_rate_lf                   # rad/s, the wave filter's low-frequency yaw rate; NaN when the filter is off
float64 wave_frequency                # rad/s, the wave filter's encounter-frequency estimate; NaN when the filter is off
