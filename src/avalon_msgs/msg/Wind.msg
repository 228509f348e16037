# Wind measured on the boat (the anemometer's MWV) or estimated.
std_msgs/Header header                # stamp of the measurement; frame_id "base_link"

uint8 REFERENCE_APPARENT=0            # angle/speed relative to the moving boat
uint8 REFERENCE_TRUE=1                # angle/speed relative to the water/ground
uint8 reference                       # one of REFERENCE_*

float64 angle                         # rad, (-pi, pi]: direction the wind comes FROM, relative to the bow, + = from starboard; NaN unknown
float64 speed                         # m/s, >= 0; NaN unknown
float64 true_direction                # rad, [0, 2pi) compass: direction the true wind comes FROM; NaN unknown
float64 true_speed                    # m/s, >= 0, true wind speed; NaN unknown
