"""Real time: the deadline path, platform screening, single-threaded solves.

Claims: at its time budget minmax returns a valid worst-case bound (never below the exact SDP),
says so (status ``deadline``) and the mission counts it; a platform out of reach of the horizon
adds no row and leaves the plan unchanged, one within reach keeps its rows, and the platforms
dropped before their rows are built are only ones with no row; the tau_qp
certificate is a true lower bound; every planner solves with one BLAS thread unless told
otherwise, in the library and in ``simulate``; no garbage collection starts inside a planning
step. No timing is asserted.
"""

import gc
import sys
from dataclasses import replace

import numpy as np
import pytest

from uav_mpc.bench import record_states
from uav_mpc.cli import main
from uav_mpc.collector import long_lived_frozen
from uav_mpc.mission import summarise
from uav_mpc.planners import EnemyObservation, NominalPlanner, PlannerSetup, make_planner
from uav_mpc.planners.screening import reach_distances, reachable_speed_rows
from uav_mpc.simulation import simulate
from uav_mpc.threads import blas_threads, current_blas_threads

SDP_TOL = 1e-5  # relative accuracy of the Clarabel SDP solution


@pytest.fixture(scope="module")
def mission(scenario):
    s = scenario("thesis-7.1")
    return s, record_states(s, 12)


def test_at_the_deadline_minmax_returns_a_valid_bound_and_says_so(mission):
    s, states = mission
    # One linearisation for both (the bound is compared on the same problem), the reference
    # exact whatever the machine's load.
    thesis = PlannerSetup.from_scenario(s, constraints="thesis")
    late = make_planner("minmax", replace(thesis, time_budget=1e-9))
    exact = make_planner("minmax", replace(thesis, minmax_method="sdp", time_budget=60.0))
    for st in states:
        a, b = late.plan(*st), exact.plan(*st)
        assert a.status == "deadline" and b.status == "optimal"
        assert a.cost >= b.cost * (1 - SDP_TOL)  # a worst-case bound, whenever it stops
        assert np.all(np.abs(a.u) <= s.uav.accel_max) and np.all(np.isfinite(a.path))


def test_with_the_safety_stages_a_step_stopped_by_the_budget_still_bounds_the_sdp(mission):
    s, states = mission
    # The default along-plan constraints: the budget stops the step after its first solve (no
    # re-linearisation); fresh planners linearise both about the same straight line.
    setup = PlannerSetup.from_scenario(s)
    assert setup.constraints == "along_plan"
    for st in states:
        late = make_planner("minmax", replace(setup, time_budget=1e-9)).plan(*st)
        exact = make_planner("minmax", replace(setup, minmax_method="sdp", time_budget=60.0,
                                                scp_max_solves=1)).plan(*st)
        assert late.status == "deadline" and late.solves == 1 and exact.status == "optimal"
        assert late.cost >= exact.cost * (1 - SDP_TOL)
        assert np.all(np.abs(late.u) <= s.uav.accel_max) and np.all(np.isfinite(late.path))


def test_a_solve_that_would_end_past_the_deadline_is_not_started(mission):
    s, states = mission
    planner = make_planner("nominal", PlannerSetup.from_scenario(s, time_budget=1.0))
    planner.plan(*states[0])
    assert not planner.past_deadline()  # one second leaves room for any solve
    planner._longest_solve = 2.0  # as if this step's solves took two seconds each
    assert planner.past_deadline()


def test_the_certificate_is_below_the_sdp_optimum_and_the_bound_above_it(mission):
    s, states = mission
    thesis = PlannerSetup.from_scenario(s, constraints="thesis")
    fast = make_planner("minmax", thesis)
    exact = make_planner("minmax", replace(thesis, minmax_method="sdp", time_budget=60.0))
    tq = fast._tau_qp
    for x, enemies in states:
        A, b, _ = fast.constraints(x, enemies)
        z0 = fast.Z0 @ (x - fast.x_ref)
        res, F = tq.solve(z0, A, b)
        low = tq.lower_bound(z0, res.x, tq.tau, 0.0, A, b, None, lambda G: 0.0)
        sdp = exact.plan(x, enemies).cost
        assert low <= sdp * (1 + SDP_TOL) and F >= sdp * (1 - SDP_TOL)


def test_a_mission_counts_its_deadline_steps_and_stays_out_of_every_range(scenario):
    s = scenario("thesis-7.1")
    log = simulate(s, time_budget=1e-9)
    summary = summarise(log)
    statuses = [r["status"] for r in log.trajectory]
    assert summary["deadline_steps"] == statuses.count("deadline") > 0.9 * (len(statuses) - 1)
    assert summary["reached_target"] and summary["violation_steps"] == 0
    assert summary["late_steps"] == len(statuses) - 1  # every step took longer than 1 ns


def test_the_default_budget_is_a_fraction_of_dt_and_a_bad_budget_is_refused(scenario):
    s = scenario("thesis-7.1")
    setup = PlannerSetup.from_scenario(s)
    assert 0 < setup.budget_s < s.planner.dt
    assert PlannerSetup.from_scenario(s, time_budget=0.02).budget_s == 0.02
    with pytest.raises(ValueError, match="time_budget"):
        PlannerSetup.from_scenario(s, time_budget=-1.0)


def test_simulate_refuses_a_time_budget_that_is_not_positive(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "scenarios/thesis-7.1.yaml", "--time-budget", "0",
              "--out", "/nonexistent"])
    assert e.value.code == 2 and "seconds > 0" in capsys.readouterr().err


FAR = [EnemyObservation(f"far-{i}", np.array(p), r, v) for i, (p, r, v) in enumerate(
    [((9000.0, 0.0), 300.0, 0.0), ((-4e3, 6e3), 250.0, 20.0), ((0.0, -7e3), 400.0, 15.0)])]


@pytest.mark.parametrize("mode", ["nominal", "closed_loop", "minmax"])
def test_platforms_out_of_reach_add_no_row_and_leave_the_plan_unchanged(mission, mode):
    s, states = mission
    # Screening's claim, not the deadline's: no budget cuts one of the two on a loaded machine.
    setup = PlannerSetup.from_scenario(s, time_budget=60.0)
    with_far, without = (make_planner(mode, setup) for _ in range(2))
    for x, enemies in states:
        far = [EnemyObservation(e.id, x[:2] + e.position, e.radius, e.reach_speed) for e in FAR]
        rows = with_far.constraints(x, enemies + far)[0].shape
        assert rows == without.constraints(x, enemies)[0].shape
        a, b = with_far.plan(x, enemies + far), without.plan(x, enemies)
        assert a.status == b.status
        np.testing.assert_allclose(a.u, b.u, atol=1e-7)
        np.testing.assert_allclose(a.path, b.path, atol=1e-5)


@pytest.mark.parametrize("mode", ["nominal", "minmax"])
def test_platforms_dropped_before_their_rows_are_built_have_none_and_the_rest_keep_theirs(
        scenario, mode):
    """Platforms at every distance around the horizon's reach, static, dormant and pursuing,
    deflected and tightened for the estimate: the screening before the rows are built drops only
    platforms the full row test drops entirely, and the others' rows are the same to the bit."""
    s = scenario("thesis-7.1")
    setup = PlannerSetup.from_scenario(s, deflection_deg=20.0)
    planner = make_planner(mode, setup)
    rng = np.random.default_rng(7)
    v_max = np.array([setup.speed_max, 0.0])
    D_N = reach_distances(v_max, setup.speed_max, setup.dt, setup.horizon)[-1]
    dropped = ruled = 0
    for trial in range(300):
        heading = rng.uniform(0, 2 * np.pi)
        x = np.concatenate([rng.uniform(-1e3, 1e3, 2), rng.uniform(0, setup.speed_max) *
                            np.array([np.cos(heading), np.sin(heading)]), rng.uniform(-2, 2, 2)])
        enemies = []
        for j in range(8):
            radius, bearing = rng.uniform(100, 400), rng.uniform(0, 2 * np.pi)
            distance = radius + rng.uniform(0.8, 2.0) * D_N
            # static, dormant, pursuing
            reach, top = [(0.0, 0.0), (0.0, 25.0), (25.0, 25.0)][j % 3]
            enemies.append(EnemyObservation(
                f"e{trial}-{j}", x[:2] + distance * np.array([np.cos(bearing), np.sin(bearing)]),
                radius, reach, 0.5, top))
        covariance = np.diag(rng.uniform(0, 30, 6))
        ref = planner.reference_path(x)
        ranges = planner.rows["ranges"]
        full = ranges.all_rows(x, enemies, covariance, ref)  # every platform's rows built
        near = ranges.near_platforms(x, enemies, covariance, ref)
        assert set(full[4]) <= set(near)
        for got, want in zip(planner.enemy_rows(x, enemies, covariance, ref), full):
            np.testing.assert_array_equal(got, want)
        dropped += len(enemies) - len(near)
        ruled += len(set(full[4]))
    assert dropped > 100 and ruled > 50  # both sides of the reach were tried


def test_the_speed_rows_left_out_hold_for_every_input_in_the_acceleration_box(scenario):
    """A speed row is left out only where no input sequence within the acceleration limit can
    reach it from the current velocity (random sequences and the box's corners), and cruising
    near the speed limit some are left out."""
    setup = PlannerSetup.from_scenario(scenario("thesis-7.1"))
    planner = make_planner("minmax", setup)
    static = planner.rows["static"]
    normals, steps, bounds = static.normals, static.steps, static.b
    rng = np.random.default_rng(3)
    left_out = 0
    for _ in range(40):
        heading = rng.uniform(0, 2 * np.pi)
        v0 = rng.uniform(0.5, 1.0) * setup.speed_max * np.array([np.cos(heading), np.sin(heading)])
        out = ~reachable_speed_rows(normals, steps, bounds, v0, setup.dt, setup.accel_max)
        left_out += out.sum()
        corners = setup.accel_max * np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]])
        for u in [*rng.uniform(-1, 1, (50, setup.horizon, 2)) * setup.accel_max,
                  *np.repeat(corners[:, None], setup.horizon, axis=1)]:
            v = v0 + setup.dt * np.cumsum(u, axis=0)  # v_1..v_N
            reached = np.einsum("rd,rd->r", normals, v[np.maximum(steps, 1) - 1])
            assert np.all(reached[out] <= bounds[out])
    assert left_out > 0


def test_a_platform_within_reach_only_at_the_end_of_the_horizon_keeps_those_rows(scenario):
    s = scenario("thesis-7.1")
    setup = PlannerSetup.from_scenario(s, constraints="thesis")
    planner = make_planner("nominal", setup)
    x = np.array([0.0, 0.0, 30.0, 0.0, 0.0, 0.0])
    D = reach_distances(x[2:4], setup.speed_max, setup.dt, setup.horizon)
    gap = 0.5 * (D[-2] + D[-1])  # reachable at step N only
    e = EnemyObservation("late", np.array([gap + 200.0, 0.0]), 200.0)
    rows = planner.constraints(x, [e])[2]
    assert rows == 1  # the last prediction step's row, and only that one
    along = make_planner("nominal", replace(setup, constraints="along_plan"))
    assert along.constraints(x, [e])[2] == setup.horizon  # along the plan: the platform whole


def test_the_reach_bound_holds_for_every_plan(scenario):
    """D_k bounds |p_k - p_0| for the extreme plans: full acceleration in any direction."""
    s = scenario("thesis-7.1")
    setup = PlannerSetup.from_scenario(s)
    planner = make_planner("nominal", setup)
    x = np.array([0.0, 0.0, 40.0, -10.0, 0.0, 0.0])
    D = reach_distances(x[2:4], setup.speed_max, setup.dt, setup.horizon)
    for angle in np.linspace(0, 2 * np.pi, 16, endpoint=False):
        target = 1e5 * np.array([np.cos(angle), np.sin(angle)])
        far = make_planner("nominal", PlannerSetup.from_scenario(s, target=target)).plan(x, [])
        assert np.all(np.linalg.norm(far.path - x[:2], axis=1) <= D + 1e-6)
    assert planner.plan(x, []).status == "optimal"


class _Recording(NominalPlanner):
    """The nominal planner, noting how many BLAS threads its solves ran with."""

    def __init__(self, setup):
        super().__init__(setup)
        self.threads = []

    def _optimise(self, *args):
        self.threads.append(current_blas_threads())
        return super()._optimise(*args)


def test_library_planners_and_simulate_solve_with_one_blas_thread(scenario):
    s = scenario("head-on-30")
    x0 = np.concatenate([s.uav.position, s.uav.velocity, np.zeros(2)])
    with blas_threads(2):  # whatever the caller's process uses (SCS's OpenBLAS stays at 1)
        before = current_blas_threads()
        planner = _Recording(PlannerSetup.from_scenario(s))
        planner.plan(x0, [])
        simulate(s, planner=planner)
        assert current_blas_threads() == before  # and it is left as it was
        told = _Recording(replace(PlannerSetup.from_scenario(s), blas_threads=None))
        told.plan(x0, [])
    assert 2 in before
    assert len(planner.threads) > 100 and all(set(t) == {1} for t in planner.threads)
    assert told.threads == [before]


@pytest.mark.parametrize("mode", ["nominal", "closed_loop", "minmax"])
def test_no_garbage_collection_starts_inside_a_planning_step(mission, mode):
    """Collections due during the body of ``MpcPlanner.plan`` start after it
    (uav_mpc.collector): here every allocation makes one due."""
    s, states = mission
    planner = make_planner(mode, PlannerSetup.from_scenario(s))
    starts = {"inside": 0, "outside": 0}

    def count(phase, info):
        if phase == "start":
            starts["inside" if _in_plan(sys._getframe(1)) else "outside"] += 1

    thresholds = gc.get_threshold()
    gc.callbacks.append(count)
    gc.set_threshold(1, 1, 1)
    try:
        for x, enemies in states:
            planner.plan(x, enemies)
    finally:
        gc.set_threshold(*thresholds)
        gc.callbacks.remove(count)
    assert starts["inside"] == 0
    assert starts["outside"] >= len(states)  # they do start, once the step is over
    assert gc.isenabled()


def test_what_is_alive_when_a_mission_starts_is_out_of_every_collection_during_it(mission):
    """simulate freezes what is alive at its start (collector.long_lived_frozen):
    a full collection during the mission walks the objects made since, not the process's."""
    s, _ = mission
    long_lived = [[i] for i in range(50_000)]  # tracked objects alive before the mission
    planner = make_planner("nominal", PlannerSetup.from_scenario(s))
    frozen = []
    plan = planner.plan

    def counted(*args, **kwargs):
        frozen.append(gc.get_freeze_count())
        return plan(*args, **kwargs)

    planner.plan = counted
    simulate(s, planner=planner)
    assert len(frozen) > 100 and min(frozen) >= len(long_lived)
    assert gc.get_freeze_count() == 0  # and within its reach again after it


def test_a_mission_inside_a_frozen_block_leaves_the_outer_freeze_in_place():
    with long_lived_frozen():  # as the bench around its replays
        outer = gc.get_freeze_count()
        with long_lived_frozen():  # as simulate inside it
            pass
        assert outer > 0 and gc.get_freeze_count() == outer
    assert gc.get_freeze_count() == 0


def test_a_mission_leaves_frozen_what_its_caller_had_frozen():
    keep = [[i] for i in range(1000)]  # noqa: F841  (alive, as a node's start-up)
    gc.freeze()  # as run_node does
    try:
        before = gc.get_freeze_count()
        with long_lived_frozen():  # as simulate inside such a process
            pass
        assert gc.get_freeze_count() >= before > 0
    finally:
        gc.unfreeze()


def _in_plan(frame) -> bool:
    """Whether ``frame`` runs inside the body of MpcPlanner.plan."""
    while frame is not None:
        code = frame.f_code
        if code.co_name == "plan" and code.co_filename.endswith("base.py"):
            return True
        frame = frame.f_back
    return False
