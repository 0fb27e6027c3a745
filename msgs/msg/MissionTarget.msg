# The target the planner currently flies to, latched by /planner on its ~/target topic
# (reliable, transient-local, depth 1) when a runtime goal (/goal_pose or the FlyMission
# action) replaces the scenario's: the simulator ends the mission within its radius.

# header.stamp: when the goal was accepted; header.frame_id: "map".
std_msgs/Header header

# Target position in map [m] (z = 0) and the radius of the target region [m].
geometry_msgs/Point position
float64 radius
