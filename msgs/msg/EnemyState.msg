# One enemy (threat) as seen by the planner.
# SI units, ENU axes, all positions/velocities expressed in frame "map".

# Unique enemy identifier, e.g. "e1" (stable across messages).
string id

# Enemy position in map [m] (z = altitude above the map origin).
geometry_msgs/Point position

# Enemy velocity in map [m/s]; zero for static enemies.
geometry_msgs/Vector3 velocity

# True firing range [m]: the UAV is hit inside this distance.
float64 range

# Planning margin [m] added to range by the planner (keep-out radius = range + buffer).
float64 buffer

# Threat layer index, 1-based (1 = outermost / first layer to cross).
uint8 layer

# True while the enemy is pursuing the UAV.
bool active

# True if the enemy can move at all (false = fixed site).
bool mobile

# Speed at which it can close in on the UAV now [m/s]: its top speed while pursuing, else 0.
# The planner keeps out of the disc of radius range + buffer + reach_speed * t.
float64 reach_speed
