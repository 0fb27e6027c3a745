# A target ringed by platforms: six static ranges around it overlap one another, so no path
# reaches the target outside every range. The planner holds outside and the mission ends at
# max_time with end_reason no_safe_path, headless (uav-mpc simulate) and through the ROS stack
# (uav-mpc launch) alike (tests/ros/test_end_reason.py).
name: ringed
source: "a layout of the test suite's own (not from the thesis)"
planner:
  mode: nominal
  horizon: 10
  dt: 0.5
  q: 1.0
  r: 10.0
uav:
  position: [0.0, 0.0]
  velocity: [40.0, 0.0]
  speed_max: 60.0
  accel_max: 20.0
target:
  position: [2000.0, 0.0]
  radius: 25.0
defence_layers: [3000.0]
enemies:
  - {id: ring-0, position: [2400.0, 0.0], range: 300.0, layer: 1, speed_max: 0.0}
  - {id: ring-60, position: [2200.0, 346.4], range: 300.0, layer: 1, speed_max: 0.0}
  - {id: ring-120, position: [1800.0, 346.4], range: 300.0, layer: 1, speed_max: 0.0}
  - {id: ring-180, position: [1600.0, 0.0], range: 300.0, layer: 1, speed_max: 0.0}
  - {id: ring-240, position: [1800.0, -346.4], range: 300.0, layer: 1, speed_max: 0.0}
  - {id: ring-300, position: [2200.0, -346.4], range: 300.0, layer: 1, speed_max: 0.0}
noise:
  process_std: 0.0
  process_bound: 0.0
  measurement_std: 0.0
seed: 0
max_time: 30.0
