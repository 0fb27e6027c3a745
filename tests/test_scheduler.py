"""The planner's input scheduler, the model's one-step propagation and the estimator's two-fix
start: the rules the planner and estimator nodes delegate to the core, checked without DDS."""

import numpy as np
import pytest

from uav_mpc.clock import step_ns
from uav_mpc.estimator import two_fix_start, two_fix_state
from uav_mpc.model import extended_model, lift
from uav_mpc.planners import EnemyObservation
from uav_mpc.scheduler import STALE_PERIODS, InputScheduler

DT = 0.2
T = [step_ns(k, DT) for k in range(10)]  # stamps of steps 0..9
ENEMIES = [EnemyObservation("e1", np.array([100.0, 0.0]), 30.0, 0.0)]


def feed(s: InputScheduler, k: int, live: bool = True, status: bool = True) -> None:
    """Everything the stack publishes for step k: status, estimate, platforms, command before."""
    if status:
        s.status(T[k], k, running=True, live=live)
    s.estimate(T[k], [k, 0.0, 5.0, 0.0], live)
    s.platforms(T[k], ENEMIES, live)
    if k > 0:
        s.command_applied(T[k - 1], [0.1 * k, 0.0])


def test_without_a_simulator_the_newest_step_with_estimate_and_platforms_is_planned():
    s = InputScheduler(DT)
    s.estimate(T[1], [1.0, 2.0, 3.0, 4.0], live=True)
    assert s.next_step() is None  # no platforms for that stamp yet
    s.platforms(T[1], ENEMIES, live=True)
    stamp, x, enemies = s.next_step()
    assert stamp == T[1] and enemies is ENEMIES
    assert x == pytest.approx([1, 2, 3, 4, 0, 0])  # no command known: zero previous input
    s.take(stamp)
    assert s.next_step() is None  # planned once


def test_the_previous_input_is_the_command_applied_from_the_step_before():
    s = InputScheduler(DT)
    feed(s, 0)
    s.take(T[0])
    feed(s, 1)
    stamp, x, _ = s.next_step()
    assert stamp == T[1] and x[4:] == pytest.approx([0.1, 0.0])


def test_a_restarted_planner_plans_no_latched_step_but_step_0_and_then_the_next_live_one():
    s = InputScheduler(DT)
    for k in range(4):
        feed(s, k, live=False)  # the latched history a restarted planner receives first
    stamp, _, _ = s.next_step()
    assert stamp == T[0]  # step 0, which the simulator waits for however long
    s.take(stamp)
    assert s.next_step() is None  # steps 1-3 were announced before this process listened
    feed(s, 4, live=True)
    assert s.next_step()[0] == T[4]


def test_with_a_simulator_a_step_not_announced_running_is_not_planned():
    s = InputScheduler(DT)
    feed(s, 0)
    s.take(T[0])
    feed(s, 1, status=False)
    s.status(T[1], 1, running=False, live=True)  # the mission ended at step 1
    assert s.next_step() is None


def test_an_input_silent_for_more_than_two_periods_is_stale_and_named():
    s = InputScheduler(DT)
    feed(s, 0)
    s.take(T[0])
    for k in range(1, STALE_PERIODS + 2):
        s.status(T[k], k, running=True, live=True)
        s.platforms(T[k], ENEMIES, live=True)  # the estimator has stopped after step 0
    stale = s.stale()
    assert stale.t == T[STALE_PERIODS + 1] and stale.names == ["estimate"]
    assert stale.newest["estimate"] == T[0]


def test_fresh_inputs_are_not_stale():
    s = InputScheduler(DT)
    for k in range(4):
        feed(s, k)
        s.take(s.next_step()[0])
    assert s.stale() is None


def test_the_prediction_to_now_applies_the_commands_flown_since_the_newest_estimate():
    s, model = InputScheduler(DT), extended_model(DT)
    feed(s, 0)
    s.take(T[0])
    s.command_applied(T[0], [1.0, 0.0])
    s.command_applied(T[1], [1.0, -1.0])
    x = s.predicted(T[2], model)
    x0 = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    expected = model.propagate(model.propagate(x0, np.array([1.0, 0.0])), np.array([1.0, -1.0]))
    assert x == pytest.approx(expected)


def test_propagate_is_one_row_of_the_stacked_prediction():
    model = extended_model(DT)
    x = np.array([1.0, -2.0, 3.0, 4.0, 0.5, -0.5])
    u = np.array([0.3, 0.7])
    Phi, Gamma = lift(model.A, model.B, 1)
    assert model.propagate(x, u) == pytest.approx(Phi @ x + Gamma @ (u - x[4:]))


def test_two_fixes_give_the_exact_state_of_a_noiseless_double_integrator():
    model = extended_model(DT)
    x = np.array([10.0, 20.0, 3.0, -4.0, 0.0, 0.0])
    u = np.array([0.5, 1.0])
    y_a, x_b = x[:2], model.propagate(x, u)
    assert two_fix_state(y_a, x_b[:2], u, DT) == pytest.approx(x_b)


def test_the_two_fix_start_takes_the_oldest_consecutive_finite_pair_once_its_command_is_known():
    fixes = {2: np.array([0.0, 0.0]), 4: np.array([1.0, 0.0]), 5: np.array([2.0, 0.0]),
             6: np.array([3.0, 0.0]), 3: np.array([np.nan, 0.0])}
    assert two_fix_start(fixes, {}, DT) is None  # waits for the command flown from step 4
    ka, kb, x = two_fix_start(fixes, {4: np.zeros(2), 5: np.zeros(2)}, DT)
    assert (ka, kb) == (4, 5) and x == pytest.approx([2.0, 0.0, 5.0, 0.0, 0.0, 0.0])


def test_at_most_max_pending_inputs_wait_and_the_farthest_ahead_are_dropped():
    s = InputScheduler(DT, max_pending=3)
    for k in (9, 8, 7):  # future estimates waiting for their platforms
        assert s.estimate(T[k], [k, 0.0, 5.0, 0.0], live=True)
    assert not s.estimate(T[1], [1.0, 0.0, 5.0, 0.0], live=True)  # one dropped: step 9's
    assert sorted(s.estimates) == [T[1], T[7], T[8]]
    s.platforms(T[1], ENEMIES, live=True)
    assert s.next_step()[0] == T[1]  # the step due is still planned


def test_the_estimates_covariance_is_kept_by_stamp_until_an_older_step_is_forgotten():
    s = InputScheduler(DT)
    for k in (1, 2):
        s.estimate(T[k], [k, 0.0, 5.0, 0.0], live=True, covariance=k * np.eye(6))
    s.platforms(T[2], ENEMIES, live=True)
    stamp, _, _ = s.next_step()
    s.take(stamp)
    assert list(s.covariances) == [T[2]] and s.covariances[T[2]] == pytest.approx(2 * np.eye(6))
