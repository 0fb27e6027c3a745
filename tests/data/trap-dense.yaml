defence_layers:
- 3000.0
- 2000.0
- 700.0
enemies:
- buffer: 0.0
  id: e0
  layer: 2
  position:
  - 1022.2896305458028
  - 4302.1373908537225
  range: 254.17410665114613
  speed_max: 30.614233305091222
- buffer: 25.0
  id: e1
  layer: 2
  position:
  - 4484.163670400645
  - 3978.2233282966467
  range: 262.85531813128983
  speed_max: 14.587375239923505
- buffer: 0.0
  id: e2
  layer: 3
  position:
  - 3089.6535298285585
  - 3897.995031171458
  range: 209.46773336161797
  speed_max: 30.10471768798986
- buffer: 25.0
  id: e3
  layer: 3
  position:
  - 2637.949774105881
  - 3319.951675612063
  range: 313.4745193435403
  speed_max: 17.56717846694498
- buffer: 25.0
  id: e4
  layer: 2
  position:
  - 1184.8834982603025
  - 3354.2691956461404
  range: 265.31282268863157
  speed_max: 22.03797490166332
- buffer: 0.0
  id: e5
  layer: 3
  position:
  - 2317.9062906848308
  - 3909.479685117928
  range: 196.49928521547696
  speed_max: 27.107594759497218
- buffer: 25.0
  id: e7
  layer: 3
  position:
  - 2761.3783961659783
  - 4468.224135572996
  range: 279.0574748580644
  speed_max: 0.0
- buffer: 25.0
  id: e8
  layer: 2
  position:
  - 3381.778556018391
  - 5458.129064544115
  range: 360.9980683405823
  speed_max: 0.0
max_time: 300.0
name: random-dense
noise:
  measurement_std: 0.08007183459388378
  process_bound: 3.0
  process_std: 0.3541028803189161
planner:
  deflection_deg: 0.0
  deflection_trigger_deg: 22.5
  dt: 0.2
  horizon: 12
  mode: minmax
  q: 1.0
  r: 10.0
seed: 711288722
source: Table 7.1, Figs 7.1-7.5
target:
  position:
  - 2771.877606235813
  - 3771.3788539594016
  radius: 25.0
uav:
  accel_max: 20.0
  position:
  - 4672.8686423508025
  - 6609.736372711055
  speed_max: 60.0
  velocity:
  - -11.129454705691606
  - -16.617317411482485
