"""The mission's step rules, shared by the headless loop and the simulator node.

Sample step k is at mission time t_k = k dt. A mission ends at the first step where the UAV is
within the target radius (``reached_target``), else at the last step, ``floor(max_time / dt)``
(``max_time``). The disturbance flown over a step is the drawn one, or zero in a noiseless
scenario (process_std = 0), so that the draw itself keeps the random streams aligned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scenario import Scenario

REACHED_TARGET = "reached_target"  # end reason: the UAV is within target.radius
MAX_TIME = "max_time"  # end reason: t_k reached max_time


def step_ns(k: int, dt: float) -> int:
    """Mission time of sample step k (dt in s) in integer ns: the stamp of its messages."""
    return round(k * dt * 1e9)


@dataclass(frozen=True)
class MissionClock:
    """Steps, times and the end of one mission (SI units)."""

    dt: float  # s, sample period
    max_time: float  # s
    target: np.ndarray  # (2,) m, target position
    radius: float  # m, target radius
    process_std: float  # m/s^2, disturbance standard deviation

    @classmethod
    def of(cls, scenario: Scenario) -> MissionClock:
        """The clock of ``scenario``."""
        return cls(scenario.planner.dt, scenario.max_time, scenario.target.position,
                   scenario.target.radius, scenario.noise.process_std)

    @property
    def steps(self) -> int:
        """Index of the last step: the mission ends at step ``steps`` at the latest."""
        return int(math.floor(self.max_time / self.dt + 1e-9))

    def time(self, k: int) -> float:
        """Mission time t_k (s) of step k, rounded to the nanosecond."""
        return round(k * self.dt, 9)

    def reached(self, position: np.ndarray) -> bool:
        """Whether a UAV at ``position`` (2,) m is within the target radius."""
        return bool(np.linalg.norm(position - self.target) <= self.radius)

    def end(self, k: int, position: np.ndarray) -> str | None:
        """Why the mission ends at step k with the UAV at ``position``, or None if it goes on."""
        if self.reached(position):
            return REACHED_TARGET
        if k >= self.steps:
            return MAX_TIME
        return None

    def gate(self, w: np.ndarray) -> np.ndarray:
        """The disturbance (2,) m/s^2 flown for the draw ``w``: zero in a noiseless mission."""
        return w * (self.process_std > 0)
