# Liveness signal every node publishes at 2 Hz.
std_msgs/Header header                # stamp: when this was produced (sim or wall time)

uint8 STATE_OK=0
uint8 STATE_WARN=1
uint8 STATE_ERROR=2
uint8 STATE_FINISHED=3                # ending on purpose (e.g. the simulator's run is complete): not dead, do not restart

string node_name                      # fully qualified node name
uint64 sequence                       # increments by one per heartbeat; restarts at 0 with the process
uint32 pid                            # operating-system process id
uint8 state                           # node's own view of itself, one of STATE_*
