# The robust configuration of the planner (launch/planner.launch.py loads this file). Unset
# parameters keep their defaults: the scenario's horizon, weights, deflection and disturbance
# bound. Each one can also be changed while the node runs: `ros2 param set /planner mode nominal`.
planner:
  ros__parameters:
    mode: minmax
