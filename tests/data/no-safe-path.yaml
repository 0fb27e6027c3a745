# issue 9: the UAV flies at full speed straight at a guard (55 m/s, 300 m range + 50 m buffer)
# that stands between it and the target. For most of the 20 s no plan keeps out of the guard's
# reach (the hard problem is infeasible): the planner must hold outside rather than push
# through, and the mission ends at max_time with end_reason no_safe_path.
name: no-safe-path
source: "issue 9 (not from the thesis)"
planner:
  mode: closed_loop
  horizon: 10
  dt: 0.2
  q: 1.0
  r: 10.0
uav:
  position: [0.0, 0.0]
  velocity: [60.0, 0.0]
  speed_max: 60.0
  accel_max: 20.0
target:
  position: [1500.0, 0.0]
  radius: 25.0
defence_layers: [3000.0]
enemies:
  - {id: guard, position: [650.0, 0.0], range: 300.0, layer: 1, speed_max: 55.0, buffer: 50.0}
noise:
  process_std: 0.5
  process_bound: 3.0
  measurement_std: 1.0
seed: 0
max_time: 20.0
