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
