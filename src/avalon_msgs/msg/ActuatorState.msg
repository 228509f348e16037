# Measured servo positions (position feedback or simulator).
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

float64 rudder_left                   # rad, measured left rudder angle, + turns the bow to starboard; NaN unknown
float64 rudder_right                  # rad, measured right rudder angle; NaN unknown
float64 sail                          # rad, (-pi, pi], measured boom angle, + = boom to starboard; NaN unknown
float64 rudder_left_target            # rad, target the servo is moving to; NaN unknown
float64 rudder_right_target           # rad; NaN unknown
float64 sail_target                   # rad; NaN unknown
bool failsafe_active                  # true: the servo driver's command timeout put the servos in the safe position
