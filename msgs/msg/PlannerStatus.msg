# Outcome of one MPC planning step. SI units unless noted; frame "map" (ENU).

# header.stamp: time of the solve; header.frame_id: "map".
std_msgs/Header header

# Planner formulation: "nominal" | "closed_loop" | "minmax".
string mode

# Solver outcome: "optimal" | "relaxed" | "fallback" | other solver-specific strings.
string solver_status

# Wall-clock solve time of this step [ms].
float64 solve_time_ms

# Objective value of the accepted solution [dimensionless]; NaN if none.
float64 cost

# True if constraints were softened (slack) to obtain this step's solution.
bool relaxed

# True if the problem was infeasible at this step (before relaxation/fallback).
bool infeasible

# True if the fallback controller produced the command at this step.
bool fallback

# Planning step counter, starting at 0.
uint32 step

# Cumulative number of relaxed steps since the mission started.
uint32 relaxed_steps

# Cumulative number of fallback steps since the mission started.
uint32 fallback_steps

# First control input applied: [ax, ay] acceleration in map [m/s^2].
float64[] first_input

# Largest slack on the enemy constraints [m]; 0 unless relaxed.
float64 slack

# First entry of the decision vector [m/s^2]: du_0 (nominal) or the perturbation g_0
# (closed_loop, minmax) on top of the feedback du = -K e + g.
float64[] first_decision

# Smallest distance from the planned-from estimate to a platform's true firing range
# (distance - range) [m], over all platforms; +inf without platforms. Negative: inside a range.
float64 clearance

# The planned accelerations u_0 .. u_{N-1}, u_j applied from the header stamp + j dt, flattened
# [ax_0, ay_0, ax_1, ay_1, ...] in map [m/s^2]; empty when the planner gives none. During a
# planner outage the simulator flies this tail of the last plan it heard (sim_pkg.sim_node).
float64[] planned_inputs
