"""The mission's random inputs: process disturbance and position-fix noise, from one seed."""

from __future__ import annotations

import numpy as np

from .model import NU
from .scenario import Scenario


class NoiseSource:
    """Process disturbance (m/s^2, clipped to +/- bound unless 0) and measurement noise (m).

    Two independent streams spawned from ``seed`` so that changing one noise level leaves the
    other realisation unchanged.
    """

    def __init__(self, scenario: Scenario, seed: int):
        self.noise = scenario.noise
        proc, meas = np.random.SeedSequence(seed).spawn(2)
        self._proc, self._meas = np.random.default_rng(proc), np.random.default_rng(meas)

    def disturbance(self) -> np.ndarray:
        """The next disturbance draw (2,) m/s^2 (gate it with :meth:`MissionClock.gate`)."""
        w = self._proc.standard_normal(NU) * self.noise.process_std
        b = self.noise.process_bound
        return np.clip(w, -b, b) if b > 0 else w

    def measurement(self) -> np.ndarray:
        """The next position-fix error (2,) m."""
        return self._meas.standard_normal(2) * self.noise.measurement_std
