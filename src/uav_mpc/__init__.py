"""uav_mpc: robust model-predictive mission planning for UAVs (Jardine, RMC 2015), ROS-free core.

Modules, one concept each:

- :mod:`uav_mpc.scenario`     mission files -> typed, validated objects
- :mod:`uav_mpc.model`        extended double integrator, DARE, stacked prediction matrices
- :mod:`uav_mpc.constraints`  enemy half-planes (with deflection), speed polygon, accel box
- :mod:`uav_mpc.planners`     nominal, closed_loop and minmax planners behind one interface
- :mod:`uav_mpc.estimator`    Kalman filter on the extended state
- :mod:`uav_mpc.plant`        the true unicycle; :mod:`uav_mpc.enemies` the defence system
- :mod:`uav_mpc.noise`        disturbance and fix noise; :mod:`uav_mpc.initial` the start state
- :mod:`uav_mpc.clock`        the mission's step rules (t_k, end, disturbance gate)
- :mod:`uav_mpc.simulation`   the headless mission loop
- :mod:`uav_mpc.mission`      a mission as typed rows; :mod:`uav_mpc.outputs` its files
- :mod:`uav_mpc.scenarios`    the shipped scenario files
"""

__version__ = "0.1.0"
