# Liveness of one node from its heartbeats.
string name                           # node name
uint8 level                           # avalon_msgs/HealthStatus LEVEL_*
bool alive                            # false: countdown reached zero
bool hung                             # true: the process exists but is stopped/silent
uint32 restarts_requested             # restart requests sent to the launcher
float64 heartbeat_age                 # s since the last heartbeat, >= 0; NaN never seen
