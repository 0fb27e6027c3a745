"""Safety beyond the thesis's missions: estimation error in the constraints, pursuers
predicted over the horizon, half-planes along the plan, keep-out when no plan is safe, and a
fallback that flies the last safe plan."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from uav_mpc.assumptions import ESTIMATION_KAPPA, PURSUIT_MARGIN_TIME_S
from uav_mpc.enemies import DefenceSystem
from uav_mpc.mission import summarise
from uav_mpc.planners import ClosedLoopPlanner, EnemyObservation, PlannerSetup, make_planner
from uav_mpc.planners.enemy_motion import predict_platforms
from uav_mpc.scenario import EnemyConfig, load_scenario
from uav_mpc.simulation import NO_SAFE_PATH, simulate

DATA = Path(__file__).resolve().parent / "data"
MODES = ("nominal", "closed_loop", "minmax")
INNER_1 = np.array([2500.0, 3000.0])  # static platform of thesis-7.1, range 250 m


def position_covariance(sigma: float) -> np.ndarray:
    """Estimate covariance (6, 6) with position standard deviation sigma (m) only."""
    return np.diag([sigma**2, sigma**2, 0.0, 0.0, 0.0, 0.0])


def clearance(path: np.ndarray, centre: np.ndarray, radius: float) -> float:
    return float(np.linalg.norm(path - centre, axis=1).min() - radius)


# --- estimation error -------------------------------------------------------------------------


@pytest.mark.parametrize("mode", MODES)
def test_a_larger_estimate_covariance_keeps_the_plan_proportionally_further_out(scenario, mode):
    s = scenario("thesis-7.1")
    obs = [EnemyObservation("inner-1", INNER_1, 250.0)]
    x = np.array(
        [2450.0, 2720.0, 40.0, 10.0, 0.0, 0.0]
    )  # 30 m south of the range, the plan rides it
    planner = make_planner(mode, PlannerSetup.from_scenario(s))
    # A position error is carried to every step unchanged (open loop): each row moves kappa sigma.
    (_, b0, n), (_, b1, _) = (
        planner.constraints(x, obs, position_covariance(sg)) for sg in (0.0, 4.0)
    )
    np.testing.assert_allclose(b0[-n:] - b1[-n:], ESTIMATION_KAPPA * 4.0, rtol=1e-9)
    gaps = {}
    for sigma in (0.0, 2.0, 6.0):
        fresh = make_planner(mode, PlannerSetup.from_scenario(s, time_budget=60.0))  # any load
        plan = fresh.plan(x, obs, covariance=position_covariance(sigma))
        assert plan.status == "optimal"
        gaps[sigma] = clearance(plan.path, INNER_1, 250.0)
    extra = {sigma: gaps[sigma] - gaps[0.0] for sigma in (2.0, 6.0)}
    assert extra[2.0] > 0.5
    assert extra[6.0] == pytest.approx(3.0 * extra[2.0], rel=0.1)  # proportional to sigma
    if mode != "minmax":  # the plan rides the moved boundary: exactly kappa sigma further out
        assert extra[6.0] == pytest.approx(ESTIMATION_KAPPA * 6.0, abs=0.1)


def test_a_corrupt_covariance_falls_back_instead_of_planning(scenario):
    s = scenario("thesis-7.1")
    planner = make_planner("closed_loop", PlannerSetup.from_scenario(s))
    x = np.array([1000.0, 0.0, 11.1, 16.6, 0.0, 0.0])
    for bad in (np.full((6, 6), np.nan), np.eye(3), -np.eye(6)):
        assert planner.plan(x, [], covariance=bad).status == "fallback"


# --- pursuers over the horizon ----------------------------------------------------------------


def test_the_pursuer_prediction_is_the_simulated_pursuit_along_the_reference_path():
    """Flown by the defences along a known UAV path, a pursuer ends where the planner predicted
    it, and the reach margin never exceeds speed_max PURSUIT_MARGIN_TIME_S."""
    dt, N = 0.2, 25
    pursuer = EnemyConfig("p", np.array([0.0, 800.0]), 200.0, 1, speed_max=30.0)
    defences = DefenceSystem((pursuer,), (5000.0,), np.zeros(2))
    uav = np.column_stack([np.linspace(-500.0, 1000.0, N), np.full(N, -100.0)])  # p_0..p_{N-1}
    flown = []
    for p in uav:
        defences.step(p, dt)
        flown.append(defences.platforms[0].position.copy())
    centres, margins = predict_platforms(
        np.array([[0.0, 800.0]]),
        np.array([30.0]),
        np.array([30.0]),
        np.array([pursuer.pursuit_gain]),
        uav,
        dt,
    )
    np.testing.assert_allclose(centres[0], np.array(flown), atol=1e-9)
    assert margins.max() == pytest.approx(30.0 * PURSUIT_MARGIN_TIME_S)
    static, none = predict_platforms(
        np.array([[0.0, 800.0]]), np.zeros(1), np.zeros(1), np.ones(1), uav, dt
    )
    np.testing.assert_array_equal(static[0], np.tile([0.0, 800.0], (N, 1)))  # static: exact
    assert not none.any()


def test_pursuers_predicted_against_many_paths_at_once_are_each_path_s_own_prediction():
    """The escape search and the route predict every platform against H paths in one call:
    each path's centres are, to the bit, those of predicting against that path alone, and
    each pursuer's those of predicting it alone."""
    rng = np.random.default_rng(5)
    H, N, dt = 6, 15, 0.5
    positions = rng.uniform(-2e3, 2e3, (5, 2))
    reach = np.array([0.0, 25.0, 0.0, 35.0, 15.0])
    threat, gains = np.maximum(reach, 20.0), rng.uniform(0.05, 1.0, 5)
    paths = np.cumsum(rng.uniform(-30, 30, (H, N, 2)), axis=1)
    together, margins = predict_platforms(positions, reach, threat, gains, paths, dt)
    assert together.shape == (H, 5, N, 2)
    for h in range(H):
        alone, same = predict_platforms(positions, reach, threat, gains, paths[h], dt)
        np.testing.assert_array_equal(together[h], alone)
        np.testing.assert_array_equal(margins, same)
        for j in range(5):
            one, _ = predict_platforms(positions[j:j + 1], reach[j:j + 1], threat[j:j + 1],
                                       gains[j:j + 1], paths[h], dt)
            np.testing.assert_array_equal(alone[j], one[0])


# --- constraints along the plan ---------------------------------------------------------------


def test_a_trap_the_fixed_normal_construction_enters_is_escaped_along_the_plan():
    """A dense random layout (pursuers waking up beside a corridor near the target): the thesis's
    construction pushes through 20+ m deep; along the plan, with predicted pursuers, it stays
    out (without the route, which keeps out too)."""
    s = load_scenario(DATA / "trap-dense.yaml")
    thesis = summarise(
        simulate(s, mode="nominal", constraints="thesis", on_infeasible="push_through",
                 route="none")
    )
    ours = summarise(simulate(s, mode="nominal", route="none"))
    assert thesis["violation_steps"] > 0 and thesis["min_clearance_m"] < -20.0
    assert ours["violation_steps"] == 0 and ours["min_clearance_m"] > 0.0
    assert ours["reached_target"]
    routed = summarise(simulate(s, mode="nominal"))
    assert routed["violation_steps"] == 0 and routed["min_clearance_m"] > 0.0
    assert routed["reached_target"] or routed["end_reason"] == NO_SAFE_PATH


def test_a_pincer_of_pursuers_the_horizon_alone_enters_is_escaped_with_the_route():
    """A moderate random layout (five pursuers waking at once around a static platform): with
    the target as its only goal the UAV stalls between them and is cornered, 60+ m deep; the
    route turns it away before they close in, and it keeps out."""
    s = load_scenario(DATA / "trap-pincer.yaml")
    alone = summarise(simulate(s, mode="nominal", route="none"))
    routed = summarise(simulate(s, mode="nominal"))
    assert alone["violation_steps"] > 0 and alone["min_clearance_m"] < -20.0
    assert routed["violation_steps"] == 0 and routed["min_clearance_m"] > 10.0


# --- no safe plan: keep out -------------------------------------------------------------------


def test_without_a_safe_path_the_uav_holds_outside_and_the_mission_says_why():
    """Flying at full speed at a guard nearly as fast as the UAV: most steps have no plan that
    keeps out of its reach; every mode flies the least-exposed plan, never enters, and the
    mission ends at max_time with end_reason no_safe_path."""
    s = load_scenario(DATA / "no-safe-path.yaml")
    for mode in MODES:
        held = summarise(simulate(s, mode=mode))
        assert held["relaxed_steps"] > 10
        assert held["violation_steps"] == 0 and held["min_clearance_m"] > 0.0
        assert not held["reached_target"] and held["end_reason"] == NO_SAFE_PATH


# --- the fallback flies the last plan ---------------------------------------------------------


class LossyPicture(ClosedLoopPlanner):
    """Fault injection: every fifth step the enemy picture arrives corrupted (NaN positions);
    ``blind`` forgets the last plan first, so the fallback is the K_cl feedback to the target."""

    blind = False
    steps = 0

    def plan(self, x, enemies, covariance=None):
        self.steps += 1
        if self.steps % 5 == 0:
            enemies = [replace(e, position=np.full(2, np.nan)) for e in enemies]
            if self.blind:
                self._tail = None
        return super().plan(x, enemies, covariance)


def test_the_plan_tail_fallback_keeps_the_clearance_the_k_cl_fallback_loses(scenario):
    s = scenario("thesis-7.1")  # closed_loop rides the inner ranges' boundaries
    clean = summarise(simulate(s, mode="closed_loop", seed=0))
    tail = LossyPicture(PlannerSetup.from_scenario(s))
    blind = LossyPicture(PlannerSetup.from_scenario(s))
    blind.blind = True
    with_tail, with_k_cl = (summarise(simulate(s, planner=p, seed=0)) for p in (tail, blind))
    assert with_tail["fallback_steps"] > 10 and with_k_cl["fallback_steps"] > 10
    assert with_tail["violation_steps"] == 0 and with_tail["reached_target"]
    assert with_tail["min_clearance_m"] >= clean["min_clearance_m"] - 0.5
    assert (
        with_k_cl["min_clearance_m"] < with_tail["min_clearance_m"] - 3.0
    )  # K_cl: blind to the ranges


def test_the_fallback_plan_carries_the_remaining_inputs_and_path_of_the_last_plan(scenario):
    s = scenario("thesis-7.1")
    planner = make_planner("closed_loop", PlannerSetup.from_scenario(s))
    x = np.array([1000.0, 0.0, 11.1, 16.6, 0.0, 0.0])
    plan = planner.plan(x, [])
    N = s.planner.horizon
    assert plan.inputs.shape == (N, 2) and np.allclose(plan.inputs[0], plan.u)
    x1 = np.concatenate([plan.path[0], x[2:4] + s.planner.dt * plan.u, plan.u])
    fb = planner.fallback(x1)
    assert fb.status == "fallback"
    np.testing.assert_allclose(fb.inputs[:-1], plan.inputs[1:], atol=1e-9)
    np.testing.assert_allclose(fb.path[:-1], plan.path[1:], atol=1e-9)
    np.testing.assert_allclose(fb.u, plan.inputs[1], atol=1e-6)  # on the plan: its next input


# --- the safety stages under the time budget --------------------------------------------------


@pytest.mark.parametrize("mode", MODES)
def test_past_the_deadline_no_stage_starts_and_the_uav_still_keeps_out(mode):
    """A budget that has run out as soon as the first QP is solved: no re-linearisation, no
    escape re-solve and no keep-out stage 2 start (at most the hard QP and the keep-out stage 1
    per step, minmax's first tau_qp QP), and the UAV held by a guard still never enters."""
    s = load_scenario(DATA / "no-safe-path.yaml")
    planner = make_planner(mode, PlannerSetup.from_scenario(s, time_budget=1e-9))
    x = np.array([0.0, 0.0, 60.0, 0.0, 0.0, 0.0])
    guard = [EnemyObservation("guard", np.array([650.0, 0.0]), 350.0, 55.0)]
    solves = [planner.plan(x, guard).solves for _ in range(3)]
    assert max(solves) <= 2
    held = summarise(simulate(s, mode=mode, time_budget=1e-9))
    assert held["violation_steps"] == 0 and held["min_clearance_m"] > 0.0
    assert held["end_reason"] == NO_SAFE_PATH
