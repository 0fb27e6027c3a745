# A layout of your own: two static sites guard the approach, one mobile platform wakes up
# when the UAV crosses the inner layer. Units SI, x east, y north.
name: two-sites
source: docs tutorial
planner:
  mode: minmax
  horizon: 10
  dt: 0.2
  q: 1.0
  r: 5.0
uav:
  position: [0.0, 0.0]
  velocity: [30.0, 0.0]
  speed_max: 60.0
  accel_max: 20.0
target:
  position: [2500.0, 300.0]
  radius: 25.0
defence_layers: [1200.0, 600.0]
enemies:
  - {id: north-site, position: [1200.0, 450.0], range: 250.0, layer: 1, speed_max: 0.0}
  - {id: south-site, position: [1300.0, -350.0], range: 300.0, layer: 1, speed_max: 0.0}
  - {id: chaser, position: [2300.0, -300.0], range: 150.0, layer: 2, speed_max: 25.0}
noise:
  process_std: 0.5
  process_bound: 1.0
  measurement_std: 1.0
seed: 0
max_time: 120.0
