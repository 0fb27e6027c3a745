# Ten UAVs abreast, 150 m apart (uav_mpc.layouts.abreast: the line set back from the target until
# every start is clear of the ranges), on thesis-7.1's defences: one target, kept 60 m apart,
# arriving together. The 10-UAV lockstep benchmark's mission (docs/fleet.md). Assumed.
name: fleet-10
source: thesis Sec. 7.1 defences with a fleet of ten abreast (assumed)
planner:
  mode: minmax
  horizon: 10
  dt: 0.2
  q: 1.0
  r: 10.0
  deflection_deg: 0.0
  deflection_trigger_deg: 22.5
uavs:
  - {id: uav1, position: [1561.6, -374.4], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav2, position: [1436.8, -291.2], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav3, position: [1312.0, -208.0], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav4, position: [1187.2, -124.8], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav5, position: [1062.4, -41.6], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav6, position: [937.6, 41.6], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav7, position: [812.8, 124.8], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav8, position: [688.0, 208.0], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav9, position: [563.2, 291.2], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
  - {id: uav10, position: [438.4, 374.4], velocity: [11.1, 16.6], speed_max: 60.0, accel_max: 20.0}
fleet: {separation_m: 60.0, arrival: together, arrival_window_s: 15.0}
target:
  position: [3000.0, 3000.0]
  radius: 25.0                  # assumed
defence_layers: [3000.0, 2000.0, 700.0]
enemies:
  - {id: inner-1, position: [2500.0, 3000.0], range: 250.0, layer: 3, speed_max: 0.0}
  - {id: inner-2, position: [3500.0, 3000.0], range: 250.0, layer: 3, speed_max: 0.0}
  - {id: inner-3, position: [3000.0, 2500.0], range: 250.0, layer: 3, speed_max: 0.0}
  - {id: outer-1, position: [3500.0, 700.0], range: 400.0, layer: 1, speed_max: 20.0, buffer: 0.0}
  - {id: outer-2, position: [900.0, 1150.0], range: 400.0, layer: 1, speed_max: 20.0, buffer: 0.0}
  - {id: middle-1, position: [3500.0, 1800.0], range: 250.0, layer: 2, speed_max: 20.0, buffer: 0.0}
  - {id: middle-2, position: [2200.0, 1700.0], range: 250.0, layer: 2, speed_max: 20.0, buffer: 0.0}
noise:
  process_std: 1.0
  process_bound: 3.0
  measurement_std: 0.0          # assumed
seed: 0
max_time: 600.0
