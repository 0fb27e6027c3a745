# issue 9: moderate random layout 15 of seed 777 (uav_mpc.layouts), cut at 45 s. Five pursuers
# wake up at once and close in on the UAV from the south and north-east while it passes a
# static platform: without a route the UAV stalls between them, is cornered and entered 68 m
# deep by every mode; with the route it turns away in time and passes.
name: trap-pincer
source: uav_mpc.layouts, kind moderate
planner:
  mode: minmax
  horizon: 10
  dt: 0.2
  q: 1.0
  r: 10.0
  deflection_deg: 0.0
  deflection_trigger_deg: 22.5
  estimation_kappa: 3.0
  constraints: along_plan
  on_infeasible: keep_out
  route: graph
uav:
  position:
  - 627.1
  - 3650.5
  velocity:
  - 19.999
  - -0.15
  speed_max: 60.0
  accel_max: 20.0
target:
  position:
  - 3141.5
  - 3631.7
  radius: 25.0
defence_layers:
- 2110.2
- 1172.3
- 669.7
enemies:
- id: pursuer-0
  position:
  - 1877.8
  - 3399.1
  range: 254.0
  layer: 1
  speed_max: 19.3
  buffer: 0.0
  pursuit_gain: 0.1
- id: pursuer-1
  position:
  - 2430.5
  - 5464.6
  range: 351.0
  layer: 1
  speed_max: 21.2
  buffer: 25.0
  pursuit_gain: 0.1
- id: pursuer-2
  position:
  - 2069.1
  - 4511.9
  range: 189.0
  layer: 1
  speed_max: 24.2
  buffer: 25.0
  pursuit_gain: 0.1
- id: pursuer-3
  position:
  - 2183.6
  - 1957.9
  range: 235.0
  layer: 1
  speed_max: 18.0
  buffer: 0.0
  pursuit_gain: 0.1
- id: pursuer-4
  position:
  - 1370.5
  - 5097.0
  range: 386.0
  layer: 1
  speed_max: 13.2
  buffer: 25.0
  pursuit_gain: 0.1
- id: static-5
  position:
  - 1323.8
  - 4052.3
  range: 198.0
  layer: 1
  speed_max: 0.0
  buffer: 25.0
  pursuit_gain: 0.1
- id: static-6
  position:
  - 2755.9
  - 4611.9
  range: 224.0
  layer: 2
  speed_max: 0.0
  buffer: 0.0
  pursuit_gain: 0.1
- id: static-7
  position:
  - 1483.0
  - 2495.2
  range: 224.0
  layer: 1
  speed_max: 0.0
  buffer: 25.0
  pursuit_gain: 0.1
- id: static-8
  position:
  - 3143.6
  - 2069.7
  range: 304.0
  layer: 1
  speed_max: 0.0
  buffer: 0.0
  pursuit_gain: 0.1
noise:
  process_std: 1.88
  process_bound: 3.0
  measurement_std: 2.86
seed: 664206718
max_time: 45.0
