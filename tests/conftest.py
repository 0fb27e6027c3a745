"""Shared test fixtures: the scenario files shipped with the repository."""

from pathlib import Path

import pytest

from uav_mpc.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"


@pytest.fixture(scope="session")
def scenario():
    """Load a shipped scenario by name, e.g. ``scenario("thesis-5.1")``."""
    return lambda name: load_scenario(SCENARIOS / f"{name}.yaml")
