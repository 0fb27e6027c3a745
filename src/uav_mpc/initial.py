"""Where a mission starts: the UAV's extended state and heading at t = 0."""

from __future__ import annotations

import numpy as np

from .model import NX
from .scenario import Scenario


def initial_state(scenario: Scenario) -> np.ndarray:
    """The extended state (6,) at t = 0: position (m), velocity (m/s), zero previous input."""
    return np.concatenate([scenario.uav.position, scenario.uav.velocity, np.zeros(NX - 4)])


def initial_heading(scenario: Scenario) -> float:
    """Heading (rad) of a UAV that starts at rest: towards the target."""
    d = scenario.target.position - scenario.uav.position
    return float(np.arctan2(d[1], d[0]))
