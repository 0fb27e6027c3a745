"""Shared test fixtures: the scenario files shipped with the repository."""

from dataclasses import replace
from pathlib import Path

import pytest

from uav_mpc.scenario import load_scenario
from uav_mpc.scenarios import scenario_dir

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = scenario_dir()


@pytest.fixture(scope="session")
def scenario():
    """Load a shipped scenario by name, e.g. ``scenario("thesis-5.1")``.

    The files are the thesis's, unchanged. By default the mission is set up for the thesis's
    planner (``planner.route: none``, the MPC straight at the target), the layer most tests
    check; ``scenario(name, route=None)`` keeps the file's own planner, the route layer above the
    MPC by default (tests/test_route.py, test_missions.py's last test).
    """
    def load(name: str, route: str | None = "none"):
        s = load_scenario(SCENARIOS / f"{name}.yaml")
        return s if route is None else replace(s, planner=replace(s.planner, route=route))
    return load


#: Tests that fly whole missions, random-layout sets or Dask clusters (several seconds of CPU
#: each): ``make test`` runs them, ``make test-fast`` (``-m "not ros and not slow"``) leaves
#: them out, so that it stays within a few minutes on 2 cores. tests/test_markers.py checks
#: that each still names a test.
LONG = (
    "tests/test_stress.py::test_the_command_writes_stress_csv_with_the_issues_columns_the_plot_and_every_layout",
    "tests/test_stress.py::test_any_row_re_flies_with_simulate_from_its_saved_layout",
    "tests/test_realtime.py::test_what_is_alive_when_a_mission_starts_is_out_of_every_collection_during_it",
    "tests/test_reliability.py::test_the_relaxed_solution_equals_the_hard_one_whenever_the_hard_one_exists",
    "tests/test_campaign.py::test_a_campaign_is_reproducible_and_independent_of_the_number_of_workers",
    "tests/test_campaign.py::test_the_command_writes_campaign_csv_with_the_exact_columns_and_the_plot",
    "tests/test_batch.py::test_a_worker_killed_mid_campaign_has_its_tasks_rerun_and_the_campaign_completes",
    "tests/test_batch.py::test_the_commands_run_on_the_cluster_given_by_scheduler",
    "tests/test_batch.py::test_a_campaign_on_an_existing_cluster_gives_the_rows_of_the_serial_run",
    "tests/test_safety.py::test_a_trap_the_fixed_normal_construction_enters_is_escaped_along_the_plan",
    "tests/test_performance_bench.py::test_bench_replays_random_layouts_padded_to_each_platform_count",
    "tests/test_terminal_set.py::test_random_layouts_have_certified_sets",
    "tests/test_terminal_flight.py::test_a_planner_without_a_set_for_its_box_flies_without_the_constraint",
    "tests/test_aircraft.py::test_a_committed_turn_the_aircraft_lags_behind_is_flown_back_onto_the_states_certified",
    "tests/test_aircraft_dash.py::test_the_j3cub_whose_first_pass_was_pushed_off_the_target_reaches_it_on_a_dash",
)


def pytest_collection_modifyitems(items):
    for item in items:
        if item.nodeid.split("[")[0] in LONG:
            item.add_marker(pytest.mark.slow)
