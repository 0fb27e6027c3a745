# The whole covariance of a fleet UAV's state estimate, published by its estimator on
# <id>/uav/estimate_covariance (reliable, transient-local) just before the estimate of the same
# stamp on <id>/uav/estimate. nav_msgs/Odometry carries the position and velocity blocks only;
# the planner's estimation tightening carries the whole Kalman P (uav_mpc.estimator) forward,
# position-velocity and previous-input terms included, as the headless fleet does.

# header.stamp: the estimate's; header.frame_id: "map".
std_msgs/Header header

# Row-major 6x6 covariance of [p_x, p_y, v_x, v_y, u_prev_x, u_prev_y]
# [m^2, m^2/s, m^2/s^3 ... in the units of the products of those components].
float64[36] covariance
