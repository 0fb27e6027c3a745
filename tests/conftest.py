"""Shared test fixtures: the scenario files shipped with the repository."""

from pathlib import Path

import pytest

from uav_mpc.scenario import load_scenario
from uav_mpc.scenarios import scenario_dir

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = scenario_dir()


@pytest.fixture(scope="session")
def scenario():
    """Load a shipped scenario by name, e.g. ``scenario("thesis-5.1")``."""
    return lambda name: load_scenario(SCENARIOS / f"{name}.yaml")
