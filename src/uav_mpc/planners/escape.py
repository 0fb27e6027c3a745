"""Escape references: which way out when the plan's linearisation has no safe solution.

The along-plan constraints are tangents about a reference path; linearised about a path that
runs into a trap they can be infeasible although a way out exists. This module draws
ESCAPE_HEADINGS candidate manoeuvres, each accelerating at accel_max towards one heading (speed
held to speed_max), predicts the platforms against each (:func:`.enemy_motion.predict_platforms`)
and returns the one whose worst clearance over the horizon, and over coasting on for
ESCAPE_TIME_S after it, is largest: the reference the planner linearises about next.
"""

from __future__ import annotations

import numpy as np

from ..assumptions import ESCAPE_HEADINGS, ESCAPE_TIME_S
from .enemy_motion import predict_platforms


def candidate_paths(
    p0: np.ndarray,
    v0: np.ndarray,
    dt: float,
    N: int,
    speed_max: float,
    accel_max: float,
    headings: int = ESCAPE_HEADINGS,
) -> np.ndarray:
    """Positions p_1..p_N (H, N, 2) m of full-acceleration turns towards H evenly spaced headings."""
    ang = 2 * np.pi * np.arange(headings) / headings
    a = accel_max * np.column_stack([np.cos(ang), np.sin(ang)])  # (H, 2)
    p = np.tile(np.asarray(p0, float), (headings, 1))
    v = np.tile(np.asarray(v0, float), (headings, 1))
    out = np.empty((headings, N, 2))
    for k in range(N):
        v_new = v + dt * a
        speed = np.hypot(v_new[:, 0], v_new[:, 1])
        v_new *= np.minimum(1.0, speed_max / np.maximum(speed, 1e-12))[:, None]
        p = p + 0.5 * dt * (v + v_new)
        v = v_new
        out[:, k] = p
    return out


def best_escape(
    p0: np.ndarray,
    v0: np.ndarray,
    dt: float,
    speed_max: float,
    accel_max: float,
    positions: np.ndarray,
    radii: np.ndarray,
    reach_speeds: np.ndarray,
    threat_speeds: np.ndarray,
    gains: np.ndarray,
    N: int,
) -> tuple[np.ndarray, float]:
    """The candidate path (N, 2) with the largest worst clearance (m), and that clearance.

    Against the nE platforms: positions (nE, 2), planning radii (nE,), speeds and gains (nE,).
    """
    best, score = None, -np.inf
    for path in candidate_paths(p0, v0, dt, N, speed_max, accel_max):
        centres, margins = predict_platforms(
            positions, reach_speeds, threat_speeds, gains, np.vstack([p0, path[:-1]]), dt
        )
        clear = np.hypot(*(path[None] - centres).transpose(2, 0, 1)) - radii[:, None] - margins
        before = path[-2] if N > 1 else p0  # N = 1: the path is p_1 alone
        coast = path[-1] + ESCAPE_TIME_S * (path[-1] - before) / dt
        coast_clear = (
            np.hypot(*(coast - centres[:, -1]).T)
            - radii
            - margins[:, -1]
            - threat_speeds * ESCAPE_TIME_S
        )
        worst = min(float(clear.min(initial=np.inf)), float(coast_clear.min(initial=np.inf)))
        if worst > score:
            best, score = path, worst
    return best, score
