# Overall mission state. SI units.

# Possible values of state.
uint8 RUNNING=0         # mission in progress
uint8 REACHED_TARGET=1  # UAV reached the target region
uint8 TIMEOUT=2         # time or step limit exceeded
uint8 ABORTED=3         # stopped early (hit by an enemy, solver failure, user request)

# header.stamp: time of this status; header.frame_id: "map".
std_msgs/Header header

# Current state, one of the constants above.
uint8 state

# Mission time elapsed since start [s].
float64 time_s

# Planning step counter, starting at 0.
uint32 step

# Human-readable detail, e.g. why the mission was aborted (may be empty).
string message
