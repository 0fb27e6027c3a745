"""Runtime goals: whether a new target can be flown to; the clearance to the ranges.

ROS-free: the planner node serves ``/goal_pose`` and the FlyMission action with these. A target
is refused when it is not finite or lies inside a platform's planning disc (range + buffer):
the constraints of every step would keep the UAV from ever reaching it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .planners.observation import EnemyObservation


def goal_rejection(
    target: np.ndarray, radius: float, enemies: Sequence[EnemyObservation]
) -> str | None:
    """Why a target (2,) m with region ``radius`` m cannot be flown to, or None if it can."""
    target = np.asarray(target, float)
    if target.shape != (2,) or not np.all(np.isfinite(target)):
        return f"target: expected finite x, y in metres, got {target.tolist()}"
    if not (np.isfinite(radius) and radius > 0):
        return f"radius: expected a finite number > 0 (m), got {radius!r}"
    for e in enemies:
        d = float(np.linalg.norm(target - e.position))
        if d <= e.radius:
            return (
                f"target ({target[0]:.1f}, {target[1]:.1f}) m is inside the range of platform "
                f"{e.id} "
                f"({e.radius:.1f} m with its buffer, {d:.1f} m from it at ({e.position[0]:.1f}, "
                f"{e.position[1]:.1f}) m): choose a target outside every range"
            )
    return None


def clearance(position: np.ndarray, centres: np.ndarray, ranges: np.ndarray) -> float:
    """Smallest distance from ``position`` (2,) to a firing range: min |p - c_e| - range_e (m).

    ``centres`` (n, 2) m and ``ranges`` (n,) m are the platforms' positions and true ranges;
    +inf without platforms, negative inside a range (the ``min_clearance_m`` of summary.json).
    """
    if len(ranges) == 0:
        return float("inf")
    return float(
        np.min(np.linalg.norm(np.asarray(centres) - position, axis=1) - np.asarray(ranges))
    )
