# One fleet UAV's latest plan as it tells the other UAVs' planners (uav_mpc.fleet_pilot:
# FleetPilot.latest, what the headless fleet hands them), published by its planner on
# <id>/planner/fleet_plan (reliable, transient-local) before its command, every step it plans.
# An empty path_xy says the UAV has left the mission (its planner sends one at its end status).

# header.stamp: the step it was published at; header.frame_id: "map".
std_msgs/Header header

# Mission time the plan was made at [s]: that step's, or an earlier one's when this step's plan
# is not passed on (a fallback without a solved plan keeps the last one told).
float64 plan_time_s

# The plan's positions p_0 .. p_N in map [m], flattened x_0, y_0, x_1, y_1, ...: p_0 the
# estimate it planned from, p_k at plan_time_s + k dt.
float64[] path_xy

# Its remaining route length L_i from p_0 to its target [m] (uav_mpc.planners.pacing.own_remaining).
float64 remaining_m

# The fleet's arrival time T* it computed at this step [s]; NaN when the fleet's arrival is not
# "together" (uav_mpc.fleet_pilot.FleetPilot.agreed).
float64 agreed_arrival_s
