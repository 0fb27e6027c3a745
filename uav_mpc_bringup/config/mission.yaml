# Parameters of the stack in lockstep mode, given to every node by `uav-mpc launch` and
# launch/mission.launch.py: the nodes other than the simulator run on its /clock. Everything
# else comes from the nodes' defaults and the scenario file (the `scenario` parameter).
enemy:
  ros__parameters:
    use_sim_time: true
estimator:
  ros__parameters:
    use_sim_time: true
planner:
  ros__parameters:
    use_sim_time: true
