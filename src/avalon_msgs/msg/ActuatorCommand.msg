# Sailor's command to the servos.
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

float64 rudder_left                   # rad, (-pi/2, pi/2), + turns the bow to starboard
float64 rudder_right                  # rad, (-pi/2, pi/2), + turns the bow to starboard
float64 sail                          # rad, (-pi, pi], boom angle from the centreline, + = boom to starboard
