"""What the planner is told about each enemy platform."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..assumptions import DEFAULT_PURSUIT_GAIN


@dataclass(frozen=True)
class EnemyObservation:
    """A platform as the planner sees it.

    Attributes
    ----------
    id : unique name (the deflection side is remembered per id).
    position : (2,) m, ENU.
    radius : planning radius r'_e = range + buffer (m).
    reach_speed : how fast it can close in (m/s): its speed limit while it pursues, else 0.
    pursuit_gain : K_e of its pursuit law (1/s, 4.2), with which ``along_plan`` predicts it.
    speed_max : its top speed if mobile, pursuing or not (m/s); ``along_plan`` keeps the margins
        and escape rows of a dormant mobile platform at this speed (it may wake up). 0: unknown,
        only ``reach_speed`` counts.
        ``thesis`` constraints hold it still and avoid the disc it can reach by step k,
        radius + reach_speed k dt (5.15).
    """

    id: str
    position: np.ndarray
    radius: float
    reach_speed: float = 0.0
    pursuit_gain: float = DEFAULT_PURSUIT_GAIN
    speed_max: float = 0.0

    @property
    def threat_speed(self) -> float:
        """The speed (m/s) at which it may close in within a horizon: max(reach, top speed)."""
        return max(self.reach_speed, self.speed_max)

    @property
    def usable(self) -> bool:
        """Finite (2,) position and radius, reach speed >= 0, gain > 0: else a corrupt picture."""
        p = np.asarray(self.position, float)
        # math.isfinite on the scalars: numpy's costs ~1 us each, for every platform every step
        return (p.shape == (2,) and math.isfinite(p[0]) and math.isfinite(p[1])
                and math.isfinite(self.radius) and self.radius >= 0
                and math.isfinite(self.reach_speed) and self.reach_speed >= 0
                and math.isfinite(self.pursuit_gain) and self.pursuit_gain > 0
                and math.isfinite(self.speed_max) and self.speed_max >= 0)

