"""Every number the thesis does not fix, in one place.

Values stated in the thesis (ranges, speeds, horizons, Q:R, dt) come from the scenario files.
What follows are our choices where the thesis is silent; each says why.
"""

#: Speed floor of the unicycle plant (m/s). The dynamic-extension map (4.3) divides by the
#: forward speed v; when |v| is below this floor the heading rate divides by the floor instead,
#: so the plant never divides by zero and only near-zero-speed lateral commands are weakened.
SPEED_FLOOR = 1.0

#: Integration sub-steps of the unicycle plant per sample period (RK4 each).
PLANT_SUBSTEPS = 20

#: Sides of the polygon inscribed in the speed circle |v| <= speed_max (5.9). 16 sides lose
#: under 2 % of the speed limit (cos(pi/16) = 0.981).
SPEED_POLYGON_SIDES = 16

#: Exact L1 penalty on enemy-constraint slack (cost per metre of violation, per step). Exact
#: penalty theory: any weight above the largest constraint multiplier gives the hard solution
#: when it exists. Multipliers on thesis-like states (kilometres from the target, unit weights)
#: reached 1.6e6 on states feasible by under 0.1 m (tests/test_reliability.py), so 1e8 leaves
#: two orders of margin; DAQP, Clarabel and tau_qp solve the relaxed problems accurately at it.
SLACK_PENALTY = 1.0e8

#: Kalman filter noise floors. The thesis gives no filter tuning (Appendix A). With zero noise
#: in a scenario the filter still runs with these floors: position measurement variance (m^2)
#: and acceleration process variance ((m/s^2)^2).
MEASUREMENT_VAR_FLOOR = 1.0e-4
PROCESS_VAR_FLOOR = 1.0e-4

#: Initial estimate covariance: position (m^2), velocity ((m/s)^2), previous input ((m/s^2)^2).
#: The previous input is the planner's own last command, known exactly: zero variance.
INITIAL_COV = (1.0, 4.0, 0.0)

#: Default pursuit gain K_e (1/s) of mobile platforms when the scenario omits it (scenario README).
DEFAULT_PURSUIT_GAIN = 0.1

#: Terminal-cost weight on the extended state is the DARE solution of (A_bar, B_bar, C^T Q C, R);
#: this regularises the state weight (the position-only weight is only semidefinite).
DARE_STATE_REGULARISATION = 1.0e-6

#: Deflection side: chosen once per platform when first triggered, +1 = counter-clockwise
#: rotation of the tangent point about the platform (5.17). The side is the one the UAV is
#: already drifting to (sign of the cross product of heading and bearing); exactly head-on
#: picks counter-clockwise.
DEFLECTION_DEFAULT_SIDE = 1

#: A sample counts as a violation when it lies deeper than this inside a true range (m). With no
#: buffer a correct planner rides a static platform's boundary exactly, and the unicycle plant
#: differs from the planner's linear model by integration error, so "never enters a range" is
#: judged with this tolerance; min_clearance_m reports the exact value.
VIOLATION_TOLERANCE_M = 0.5

#: Longest prediction horizon the planner node accepts as a parameter (steps). The thesis went to
#: N = 20; the dense QP grows as N^2 and the bench measures up to N = 30, so 200 only rejects
#: typos.
MAX_HORIZON = 200

# --- what the nodes accept from the graph (uav_mpc.gate) --------------------------

#: A command may exceed the acceleration box by this much (m/s^2) before the simulator rejects
#: it: the QP solvers meet the box to about 1e-8, so 1e-6 only rejects commands nobody planned.
COMMAND_BOX_TOLERANCE = 1.0e-6

#: Largest serialized message (bytes) a node takes off a stack topic; bigger ones are dropped
#: unread. An EnemyArray of 1,000 platforms is about 90 kB; a 100,000-platform one (9 MB) would
#: cost the planner a second to deserialise.
MAX_MESSAGE_BYTES = 256 * 1024

#: Most platforms the planner plans against; a bigger picture keeps the nearest. The thesis
#: missions have at most 7; the dense QP grows with the platform count times the horizon.
MAX_PLATFORMS = 1000

#: Messages per second (wall time) a node accepts on one input topic, and the burst above it.
#: Every stack topic carries one message per sample step: lockstep runs at 40-50 steps/s here,
#: and a restarted node receives the latched history (depth 100) at once, hence the burst.
MAX_INPUT_RATE_HZ = 1000.0
MAX_INPUT_BURST = 250

#: Most messages a node holds waiting for their partners (by stamp) per input; beyond it the one
#: stamped farthest ahead is dropped. Twice the history depth of the stack's QoS.
MAX_PENDING_STAMPS = 200

#: Wall time (s) a matched publisher must have been silent, after publishing at least once, before
#: a newcomer with the same node name replaces it: a SIGKILLed planner stays in the DDS graph
#: until its lease expires (about 20 s in Fast DDS) and its restart publishes within 2-3 s, while
#: a live planner publishes every sample period (at most 0.5 s in the scenarios; its stale-input
#: fallback every period after two).
REMATCH_SILENCE_S = 2.0

#: Default time budget of one planning step, as a fraction of the sample period dt.
#: The robust planner (tau_qp) stops iterating before the budget runs out and returns its best
#: valid worst-case bound (status ``deadline``); half the period leaves the other half for the
#: estimator, the messages and a loaded machine. Set per mission with ``planner.time_budget``
#: (s) or ``--time-budget``; nominal and closed_loop solve one QP and never need it.
TIME_BUDGET_FRACTION = 0.5

#: Share of the time budget kept back after the robust planner's last iteration, for extracting
#: the plan and the checks that follow: its iterations stop at (1 - this) of the budget.
TIME_BUDGET_RESERVE = 0.1

#: Estimation-error tightening: every enemy constraint at prediction step k is moved out
#: by kappa sqrt(n' Sigma_pp,k n), Sigma_pp,k the position block of the Kalman covariance carried
#: to step k by the planner's own prediction (Te P Te'). kappa = 3 covers 99.7 % of a Gaussian
#: error along the normal; a scenario may set planner.estimation_kappa.
ESTIMATION_KAPPA = 3.0

#: Pursuer prediction: an active pursuer is predicted over the horizon with its pursuit
#: law against the UAV's reference path; what the model cannot know (the next plan differs from
#: the reference, the law's gain is a guess) is covered by a reach margin growing at its speed
#: limit for this long (s) and then held: at 35 m/s at most 35 m.
PURSUIT_MARGIN_TIME_S = 2.0

#: Constraints along the plan: each platform's half-plane at step k is the tangent at
#: the reference path's point k (the previous plan, shifted). A solution that moved further than
#: this (m) from its reference is re-linearised and solved again, at most SCP_MAX_SOLVES solves per
#: step in all (every iterate is safe: a tangent half-plane lies outside the disc).
#: One solve per step by default, a real-time iteration: the next step linearises about this
#: step's solution. Against two, on the stress seeds 41/43 dense and 42/777 moderate (240 runs
#: each): 0 range entries either way; targets reached of 80 per mode 75/75/75 against 74/74/75
#: (nominal/closed_loop/minmax); the worst clearance of each seed and mode 15.7-42.1 m against
#: 5.0-42.1 m.
SCP_TOLERANCE_M = 10.0
SCP_MAX_SOLVES = 1

#: Keep-out policy: when the hard problem has no solution, the slack of enemy row k
#: (prediction step k = 1..N) is weighted KEEP_OUT_STEP_WEIGHT^(N - k): the least-exposed plan
#: first minimises the predicted entry of the nearest steps, then the target cost acts within it.
KEEP_OUT_STEP_WEIGHT = 2.0
#: ... and slack that reaches past a row's margins into the planning radius costs this many times
#: more than slack on the margins (a pursuer's reach margin, estimation and disturbance
#: tightening).
KEEP_OUT_RANGE_WEIGHT = 1.0e3
#: The stage-1 slacks are one per platform and block of prediction steps, the blocks doubling
#: (steps 1, 2, 3-4, 5-8, ...; planners/stages/keep_out.py keep_out_blocks), not one per row:
#: on random layouts the stage-1 QP with a slack per row (some 200 for 5 platforms at N = 20)
#: was the slowest stage of every planner (up to 30 ms CPU).

#: Escape rows: the plan's end state must be one the UAV can coast on from for this long
#: (s) without an active pursuer catching up: n . (p_N + T v_N) >= n . c_N + r + reach_speed T.
#: T = 4 s is about the time the UAV needs (accel_max 20 m/s^2) to turn a full-speed closing
#: speed around, so the next plans can still turn away instead of finding themselves cornered.
ESCAPE_TIME_S = 4.0

#: Headings of the escape manoeuvres tried when the plan's linearisation has no safe solution
#: (planners/escape.py): 16, every 22.5 deg, one QP more whatever the number.
ESCAPE_HEADINGS = 16

#: Route above the horizon (planners/route.py). Each platform's disc is inflated by this
#: clearance (m), more than a pursuer's reach margin (35 m) plus the 3-sigma estimation error
#: at 3 m GPS noise (9 m), so the route's corners leave the MPC room ...
ROUTE_CLEARANCE_M = 60.0
#: ... plus what the platform can close in (its threat speed) while the UAV flies to it and
#: past it (this long, s: about the time to turn a full-speed closing speed around, as
#: ESCAPE_TIME_S), for at most ROUTE_REACH_TIME_S (s): a pursuer 4 s away at 25 m/s may be
#: 200 m nearer when the UAV passes it.
ROUTE_PASS_TIME_S = 4.0
ROUTE_REACH_TIME_S = 8.0
#: Inflation scales tried in turn when no route exists (1: full, 0: the bare planning discs).
ROUTE_INFLATION_SCALES = (1.0, 0.5, 0.0)
#: The route is searched again this often (s): pursuers at <= 35 m/s move <= 35 m meanwhile,
#: less than ROUTE_CLEARANCE_M; between searches the goal moves along the last route.
ROUTE_REPLAN_S = 1.0
#: Sides of the polygon circumscribing each inflated disc (its vertices are the graph's nodes);
#: 8 sides add at most 8 % to a detour and keep the search near 0.5 ms.
ROUTE_SIDES = 8
#: Most discs in one route graph: the graph over n discs costs O(n^3) (about 3 ms with 10 discs,
#: 26 ms with 24), and a field of 100 platforms across the track takes up to 0.9 s a search,
#: 200 platforms 8 s. Beyond it the search keeps the discs
#: nearest the UAV (a route clear of those), the others are seen at a later search, once
#: nearer. 10: a layout of at most 10 platforms is routed exactly as without the cap; 16 took
#: the p99 step of two field flights to 14 ms (10: 4-5 ms, the same clearance within 2 m).
ROUTE_MAX_DISCS = 10
#: The goal is this far along the route (s at speed_max, 300 m at 60 m/s): beyond the 90 m the
#: UAV needs to brake from full speed, so it rounds the route's corners at speed.
ROUTE_LOOKAHEAD_S = 5.0
#: Flee: the manoeuvres are compared over this look-ahead (s), and a relaxed plan makes the UAV
#: flee for this long (s) before the route is tried again.
ROUTE_FLEE_LOOK_S = 10.0
ROUTE_FLEE_HOLD_S = 3.0
#: ... unless a dash at the target, pursuers predicted with their law and reach margin, keeps
#: this clearance (m) to every planning disc until the UAV gets there (the estimation error's
#: 3 sigma at 3 m GPS noise).
ROUTE_DASH_CLEARANCE_M = 10.0
#: A route choice prepared from the predicted state (planners/route.py, Route.steer) is flown
#: while the estimate is within this distance (m) of that prediction: its search started there,
#: the goal lies ROUTE_LOOKAHEAD_S speed_max (300 m) ahead along it, so 30 m moves the route by
#: about 6 deg, and one step's disturbance and estimation error (GPS noise of 3 m) are a few
#: metres. Farther off, the choice is made anew.
ROUTE_PREPARED_TOLERANCE_M = 30.0

#: Lure and dash (planners/lure.py): when pursuers turn the UAV away, headings tried for each
#: of the lure's two legs (every 22.5 deg), how long the first is flown (s: 0 is no first leg;
#: up to 3.8 km at 60 m/s, more than the ring's diameter, so that pursuers chasing from every
#: side can be drawn off a ringed target together: the lures of 4-6 pursuers found with legs
#: of at most 32 + 24 s were at that limit), the second at most (s: as long, so that a lure
#: can lead the pursuers out and come round them; the misses of 32 s second legs on ringed
#: layouts found their lures only late or not at all), and how often along it (s) the dash
#: to the target is checked ...
LURE_HEADINGS = 16
LURE_FIRST_S = (0.0, 4.0, 8.0, 16.0, 24.0, 32.0, 48.0, 64.0)
LURE_LOOK_S = 64.0
LURE_STEP_S = 2.0
#: ... against the reachable discs with this margin (m): the safety filter's SAFETY_MARGIN_M
#: plus its 3 sigma at 3 m GPS noise, and as much again for the pursuit law's prediction of
#: where the pursuers will be when the dash starts ...
LURE_MARGIN_M = 20.0
#: ... while the lure itself keeps this clearance (m) outside every planning disc, pursuers
#: predicted with their law and reach margin: half of ROUTE_CLEARANCE_M, the route's own.
LURE_CLEARANCE_M = 20.0
#: A lure is looked for once the UAV, pursuers chasing it, has come no nearer the target for
#: this long (s: a quarter circle round a ringed target at 1 km, at 60 m/s; a mission that
#: makes progress, as the thesis's do, never lures), and then again this often (s), also
#: while one is followed (a search costs 10-80 ms, in the preparation).
LURE_STALL_S = 30.0
LURE_REPLAN_S = 2.0

# --- a fixed-wing aircraft: the JSBSim plant, its autopilot and its envelope --------------

#: Standard gravity (m/s^2): a level turn at bank phi accelerates by GRAVITY tan(phi).
GRAVITY = 9.80665

#: Roll loop (aileron per rad of bank error, per rad/s of roll rate): a PD on the bank. On the
#: J3Cub's random admissible commands (flight_envelope.py) 8 / 0.6 tracks with a per-step error
#: of 0.74 m/s^2 RMS, against 1.17 with 3 / 0.5 and 0.86 with 8 / 1.2; a 45 deg bank step reaches
#: 63 % in about 0.6 s with any of them (the ailerons saturate).
AUTOPILOT_ROLL_GAINS = (8.0, 0.6)

#: Pitch loop (elevator per rad of pitch error, per rad/s of pitch rate): the inner loop of the
#: altitude hold. Elevator is normalised in [-1, 1]; 0.1 rad of error asks a third of it.
AUTOPILOT_PITCH_GAINS = (3.0, 1.0)

#: Altitude loop: pitch reference per m of height error (rad/m), per m/s of climb rate
#: (rad s/m), and elevator per m s of integrated error. They keep the Cub within about 10 m in
#: 45 deg turns and over its whole speed range (the integral trims the elevator: from a 26 m/s
#: trim, level flight at 42 m/s needs half the elevator's travel more).
AUTOPILOT_ALTITUDE_GAINS = (0.02, 0.05, 0.002)

#: Largest pitch the altitude loop asks away from trim (rad): 12 deg keeps the Cub off the stall.
AUTOPILOT_PITCH_LIMIT_RAD = 0.21

#: Pitch added per unit of (1/cos(phi) - 1) in a turn (rad): the extra lift of a level turn
#: asked for at once instead of after the height error builds up (0.41 at 45 deg: 2.4 deg).
AUTOPILOT_TURN_PITCH_RAD = 0.15

#: Sideslip loop (rudder per rad of beta; per rad/s of washed-out yaw rate; washout s): a
#: coordinated turn. The washout leaves the steady turn rate alone and damps the dutch roll.
AUTOPILOT_YAW_GAINS = (2.0, 0.3, 1.0)

#: Speed loop: throttle per m/s of airspeed error on top of the feed-forward of the tangential
#: command (throttle per m/s^2 from the measured authority).
AUTOPILOT_SPEED_GAIN = 0.15

#: Below the least airspeed plus AUTOPILOT_SPEED_MARGIN (m/s) the pitch reference drops by
#: AUTOPILOT_SPEED_PITCH per m/s short (rad s/m, 3 deg per m/s): the autopilot trades height
#: for speed. In light turbulence at 3000 ft the Dryden downdrafts last tens of seconds and
#: are stronger than the Cub's climb at full throttle: holding the height then cost it 10 m/s of
#: airspeed, below its least, where it could no longer bank.
AUTOPILOT_SPEED_PITCH = 0.05
AUTOPILOT_SPEED_MARGIN = 3.0

#: Rate (m/s) at which the altitude held climbs back to the trim's after it gave way to speed.
AUTOPILOT_CLIMB_BACK_MPS = 0.5

#: Bank limit of the autopilot and the planner's normal acceleration g tan(limit) (deg). 45 deg
#: is ArduPlane's default (PX4: 50): 9.8 m/s^2. At 60-65 deg the J3Cub made 17-20 m/s^2 but
#: lost 22-62 m of height (docs/aircraft.md).
BANK_LIMIT_DEG = 45.0

#: Rate limit of the command (m/s^3 per axis): 0.5 m/s^2 per 0.2 s sample step. The roll lag
#: turns a command ramp into a tracking error of about ramp x lag: on the J3Cub's random
#: admissible commands the largest per-step error was 1.6 m/s^2 at 2.5 m/s^3 and 2.6 at 5.
JERK_MAX = 2.5

#: Flight-model rate of the JSBSim plant (Hz): JSBSim's default, above the 100 Hz floor.
JSBSIM_RATE_HZ = 120.0

#: Altitude of every mission (m above sea level): 3000 ft, where the J3Cub was measured. The
#: unicycle reports it as its constant altitude.
FLIGHT_ALTITUDE_M = 914.4

#: Where the JSBSim plant's local ENU origin lies (geodetic deg): the equator, where the
#: flat-earth conversion of lat/lon to metres uses the WGS-84 meridian and equatorial radii.
JSBSIM_ORIGIN_DEG = (0.0, 0.0)

#: Speed margin over the slowest level trim (factor): the least airspeed the planner may fly is
#: the slowest trimmed level flight times sqrt(1/cos(bank limit)), so a turn at the bank limit
#: at that speed does not stall (the load factor raises the stall speed by its square root).
#: Times this extra margin for gusts.
STALL_SPEED_MARGIN = 1.1

#: Airspeed the planner starts an aircraft at when the scenario asks for less than it can fly
#: and the layouts fitted to an aircraft fly (fraction of the way from speed_min to speed_max).
CRUISE_FRACTION = 0.35

#: JSBSim turbulence (``atmosphere/turb-type`` 3, MIL-F-8785C): severity index and wind at 20 ft
#: (kt) of each level, FlightGear's mapping of light, moderate and severe.
TURBULENCE_MILSPEC = {"light": (3, 15.0), "moderate": (4, 30.0), "severe": (6, 45.0)}

#: Flown time (s) of the random admissible commands of ``uav-mpc envelope`` and of the bound
#: measured at a JSBSim mission's start: 600 sample steps of 0.2 s.
ENVELOPE_FLIGHT_S = 120.0

#: The measured bound is the largest per-axis tracking error seen, times this margin, rounded
#: up to 0.1 m/s^2. Missions ask for more than the random admissible commands do (escapes,
#: commands taken back into the envelope, turns reversed at the bank limit): with 1.1 the
#: J3Cub's minmax missions in light turbulence at dt 0.5 s had a p99 just above the bound.
DISTURBANCE_MARGIN = 1.3

# --- the terminal set (uav_mpc.terminal, chapter 8) --------------------------------

#: The S-procedure multiplier lambda of the invariance LMI is searched on this many points in
#: (rho(Phi)^2, 1), uniform in log(1 - lambda), then refined by this many golden-section steps:
#: the SDP in Q is convex only for a fixed lambda, and its optimum is unimodal in lambda on the
#: thesis's files (12 + 6 solves, 25-40 ms each).
TERMINAL_LAMBDA_GRID = 12
TERMINAL_LAMBDA_REFINE = 6
#: Margin of the SDP (relative on the rows, absolute on 1 - lambda): Clarabel reports these
#: log-det problems "optimal_inaccurate", so the set is built a little inside and then
#: certified by the exact check (uav_mpc.terminal_check), never taken on the solver's word.
TERMINAL_SDP_MARGIN = 1.0e-3
#: Bisection steps on the scale of the disturbance box when no set exists with the scenario's
#: W: the largest scale is found to 2^-8 (0.4 %).
TERMINAL_W_BISECTIONS = 8

#: Layouts fitted to an aircraft (``uav-mpc stress --plant jsbsim``) fly their pursuers at this
#: fraction of the speeds drawn for the thesis's UAV: that UAV may fly 60 m/s, the J3Cub 46 at
#: most and 33 at cruise, so half keeps the pursuers slower than the aircraft as in the thesis
#: (its 20 m/s pursuers become 10 m/s).
PURSUER_SPEED_FACTOR = 0.5

#: A layout fitted to an aircraft whose start has no certified escape (flight_envelope.
#: certified_start) moves its start back along the start heading by this much (m) at a time,
#: at most this many times. At a J3Cub's 33 m/s cruise (plus up to 8 m/s of wind) its
#: rate-limited 45 deg escape turn needs about 300 m to turn away from a range it heads for;
#: the thesis layouts keep their start only a 120-250 m corridor clear of every range
#: (mixed-s5101-005 started 171 m short of a pursuer's range, heading for it, and entered it by
#: 13 m in every mode).
AIRCRAFT_START_SETBACK_M = 50.0
AIRCRAFT_START_SETBACK_TRIES = 20

#: Safety filter (planners/safety.py): the escape's turn and the plan it follows are checked
#: against the platforms' reachable discs every SAFETY_CHECK_DT (s; the distance the UAV and a
#: disc can close between two samples is added to the margin: 10.5 m at 60 + 45 m/s); the
#: dash after the turn is checked to t = infinity in closed form.
SAFETY_CHECK_DT = 0.2
#: ... and keeps this clearance (m) beyond every reachable disc, on top of the estimation
#: error's kappa sigma: the drift of one step's bounded disturbance (under 1 m) and the
#: difference between the escape flown at the planner's dt and the one checked (a few m).
SAFETY_MARGIN_M = 10.0
#: ... and flies the rest of a committed plan with state feedback (1/s^2 per m, 1/s per m/s):
#: u = u_k + Kp (p_k - p) + Kv (v_k - v) about the plan's state now. Open loop, an aircraft's
#: tracking error (its roll lag) carried a J3Cub 50 m and 14 m/s off a 7.5 s committed turn;
#: 0.25 / 0.8 (a double integrator at 0.5 rad/s, damping 0.8) stays slow beside the roll lag.
SAFETY_TRACKING_GAINS = (0.25, 0.8)
#: ... and commits to a plan's steps only while the part of their inputs outside the
#: aircraft's envelope on the plan's own track (the rows bound it along the reference's) would
#: have moved it less than this (m): beyond, the plan asks for what the aircraft cannot fly (a
#: J3Cub's plan braked at 2 m/s^2 in a turn, three times its drag) and it leaves the states
#: certified (45 m off in 9.5 s).
SAFETY_ENVELOPE_DRIFT_M = 2.0
#: An aircraft whose roll lag is known (uav.roll_lag_s) turns its escapes at this fraction of
#: its normal limit and flies them with the feedback above towards the path certified, using
#: the rest: at the bank limit itself the autopilot's lag and the height a turn trades for
#: speed (a J3Cub gained 3 m/s in a 45 deg turn) widened a certified 180 deg escape by 45 m.
ESCAPE_NORMAL_FRACTION = 0.8
#: ... and certifies each escape also at the highest airspeed the aircraft may fly it at: the
#: airspeed of its start (or the highest of the plan's steps before it, or speed_min plus
#: ESCAPE_AIRSPEED_FLOOR_MPS, whichever is highest) plus ESCAPE_AIRSPEED_GAIN_MPS (m/s).
#: Near its bank limit a J3Cub cannot brake and trades height for speed, and below
#: speed_min + AUTOPILOT_SPEED_MARGIN its autopilot gives the height away for speed. Measured
#: (ground velocity less the steady wind, 16 s turns at 0.8 and 1.0 of the bank limit with
#: the tangential command 0, light turbulence, 8 seeds, wind 0 or 8 m/s): the largest gain
#: was 3.0 m/s from 32 m/s, 2.7 from 36, 1.2 from 40, and from 26.2 (speed_min) or 29.2 the
#: aircraft reached 33.8-34.4 m/s (speed_min + 8.2). A certified escape at the plan's
#: airspeed (28.2 m/s) flown at 33.5-35 m/s entered a range by 13 m (docs/aircraft.md).
ESCAPE_AIRSPEED_GAIN_MPS = 3.5
ESCAPE_AIRSPEED_FLOOR_MPS = 5.5
#: Most powers of Phi in the terminal polytope O (planners/rows/terminal.py) before it is given
#: up: O is complete at the first power whose rows E_P implies (10-40 on the thesis's files).
TERMINAL_POLYTOPE_STEPS = 200

# --- fleets (docs/fleet.md) ---------------------------------------------------------------
#: arrival_window_s when a fleet file does not give it (s): a quarter-minute, the window the
#: fleet's acceptance runs use.
FLEET_ARRIVAL_WINDOW_S = 15.0
#: Separation discs: another UAV's plan is trusted up to this tube (m) past the steps where its
#: full reach is smaller. Its reach (what a UAV with the same limits can do differently from
#: its plan since its next step, sqrt(2) a_max s^2 capped at 2 v_max s) bounds the near steps,
#: so the next sample keeps separation_m whatever it does; the cap keeps the far steps from
#: reserving the whole sky (a plan changes little from one step to the next).
FLEET_PLAN_TUBE_M = 10.0
#: A plan counts as fresh for this many of its sample periods; an older one (a late or
#: restarted planner, or one that fell back) is bounded by its full, uncapped reach.
FLEET_FRESH_STEPS = 2
#: Priority: a UAV yields to every UAV listed before it in ``uavs`` by widening their discs by
#: this much (m), so that in a conflict the later one moves out of the way first.
FLEET_YIELD_MARGIN_M = 10.0
#: Pacing never slows a UAV below this fraction of its top speed. 0: a UAV ahead of the fleet
#: may come to a hold (the thesis's UAV has no least speed; one with ``speed_min`` keeps that,
#: the envelope rows, and turns aside instead) - it paces only outside the defences
#: (FLEET_PACE_CLEARANCE_M), where waiting is safe, and flies flat out once inside them.
FLEET_PACE_MIN_FRACTION = 0.0
#: A UAV paces itself only while every mobile platform's planning radius, grown by its top speed
#: times FLEET_PACE_LOOK_S (a dormant pursuer may wake), is at least this far (m) from it: the
#: fleet waits out of the pursuers' reach (the abreast starts are >= 250 m from every range),
#: and a UAV near one (threading a gap, turning from it) is never slowed by the others. A static
#: range does not stop pacing: the range rows keep a slow UAV out of it as well as a fast one.
FLEET_PACE_CLEARANCE_M = 150.0
FLEET_PACE_LOOK_S = 5.0
#: ...except a UAV that would arrive earlier than its slot by more than this fraction of the
#: arrival window (it would spoil the window, typically because another UAV was turned away
#: late): it is paced, and turns back (hold_cap), no slower than FLEET_PACE_PURSUER_FACTOR x
#: every mobile platform's top speed, dormant or not. Half the window: a UAV that is a few
#: seconds early keeps flying through the pursuers' reach at full speed.
FLEET_BACK_OUT_FRACTION = 0.5
#: The safety filter's escapes in a fleet (planners/apart.py) are checked against the other
#: UAVs' plans over their turn and their dash up to this long from now (s: a horizon and more of
#: the layouts' plans), every FLEET_ESCAPE_LOOK_DT (s: at 2 x 60 m/s two UAVs close 12 m).
FLEET_ESCAPE_LOOK_S = 8.0
FLEET_ESCAPE_LOOK_DT = 0.1
#: ...nor below this factor times the fastest active pursuer's top speed (outrunning first).
FLEET_PACE_PURSUER_FACTOR = 1.3
#: Taking turns at a shared target (planners/pacing.py door_cap): a UAV that another UAV of the
#: fleet goes before (FleetPilot.goes_before: a UAV the door may not hold, else the shorter way
#: left to the same target) stays out of the door, the circle
#: of the target's radius + separation_m + this margin (m) about its centre, while that one is
#: inside it, so that its disc leaves the target to the one going first: the tube of a fresh
#: plan (FLEET_PLAN_TUBE_M), the own drift (at most 10 m), the estimates' error and the later
#: UAV's yield margin (FLEET_YIELD_MARGIN_M). Two UAVs that both come within the other's disc
#: of the target keep each other out of it (docs/fleet.md, "Taking turns at a shared target").
FLEET_DOOR_MARGIN_M = 40.0
#: ...braking towards the door at this fraction of accel_max (its speed towards the target at
#: most sqrt(2 f a_max (d - door)); inside the door it backs out as fast).
FLEET_DOOR_BRAKE_FRACTION = 0.5
#: Real time: a fleet planner's step waits for another UAV that has told no plan of the step
#: before (nor a later one) at most this fraction of a sample period of wall time, then plans
#: with the newest plan each has told (its tube wider by the steps it missed), so that its own
#: command still goes out within the period the simulator's clock gives it. In lockstep no wall
#: time bounds the wait: the simulator moves on only once every command is in or its
#: step_timeout passed, and a planner that did not plan the step before waits for nobody
#: (planner_pkg.fleet_link.awaited).
FLEET_PLAN_WAIT_PERIODS = 0.5

# --- an aircraft's dash onto the target (planners/stages/aircraft_dash.py) -----------------
#: An aircraft looks for a certified banked dash onto the target within this distance of it
#: (m): about six turning radii of a J3Cub (140 m at 33 m/s), room for a loop back onto a
#: target its first pass missed; farther, the MPC and its route plan the approach.
AIRCRAFT_DASH_REACH_M = 800.0
#: ... a dash arrives when it passes this near the target's centre (m): well inside the
#: layouts' and thesis files' 25 m target disc, so that the tracking error of the flown dash
#: (a few m with the filter's feedback) and the sampling at dt (17 m a step at 35 m/s and
#: dt 0.5 s, a chord of 43 m at 10 m) still put a sample inside it.
AIRCRAFT_DASH_PASS_M = 10.0
#: ... each dash first turns towards one of these headings (deg from the air velocity,
#: positive to the left) for one of these times (s), then aims at the target: straight on
#: (a teardrop back when the target lies inside the turning circle) and turned away on either
#: side (a loop back); the pure pursuit from the start is tried too.
AIRCRAFT_DASH_HOLDS_DEG = (0.0, 60.0, -60.0, 120.0, -120.0)
AIRCRAFT_DASH_HOLDS_S = (3.0, 6.0, 10.0, 15.0, 20.0)
#: ... flies at most this long (s) to arrive; each step at most this many escapes are checked
#: (from the dashes whose states up to there keep out of every reachable disc, the quickest
#: first; a check of the 16 escapes is about half a millisecond).
AIRCRAFT_DASH_LONGEST_S = 60.0
AIRCRAFT_DASH_TRIES = 6
#: ... and is flown on straight past the target this long (s): its escape may start from its
#: arrival or from any point of that run on (every quarter of it), the first certified is
#: taken (past the target the pursuers round it may leave a way out straight on).
AIRCRAFT_DASH_AFTER_S = 6.0
