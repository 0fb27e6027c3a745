# Three UAVs abreast 150 m apart converging on one target past a static site, a pursuer chasing
# the nearest of them: a short fleet mission for the ROS tests (tests/ros/test_fleet.py). Assumed.
name: fleet-converge
source: assumed (ROS fleet test)
planner:
  mode: nominal
  horizon: 10
  dt: 0.5
  q: 1.0
  r: 1.0
  deflection_deg: 0.0
  deflection_trigger_deg: 22.5
uavs:
  - {id: uav1, position: [2850.0, 0.0], velocity: [0.0, 20.0], speed_max: 60.0, accel_max: 20.0}
  - {id: uav2, position: [3000.0, 0.0], velocity: [0.0, 20.0], speed_max: 60.0, accel_max: 20.0}
  - {id: uav3, position: [3150.0, 0.0], velocity: [0.0, 20.0], speed_max: 60.0, accel_max: 20.0}
fleet: {separation_m: 60.0, arrival: together, arrival_window_s: 15.0}
target:
  position: [3000.0, 1800.0]
  radius: 25.0
defence_layers: [3000.0, 1500.0]
enemies:
  - {id: site, position: [3000.0, 900.0], range: 200.0, layer: 2, speed_max: 0.0}
  - {id: chaser, position: [2200.0, 1300.0], range: 150.0, layer: 1, speed_max: 15.0}
noise:
  process_std: 1.0
  process_bound: 3.0
  measurement_std: 1.0
seed: 3
max_time: 150.0
