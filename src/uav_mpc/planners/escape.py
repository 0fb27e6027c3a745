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
    directions: np.ndarray | None = None,
) -> np.ndarray:
    """Positions p_1..p_N (H, N, 2) m of full-acceleration turns towards H evenly spaced headings.

    ``directions`` (H, 2) unit vectors replace the evenly spaced headings if given.
    """
    if directions is None:
        ang = 2 * np.pi * np.arange(headings) / headings
        directions = np.column_stack([np.cos(ang), np.sin(ang)])
    a = accel_max * np.asarray(directions, float).reshape(-1, 2)  # (H, 2)
    headings = len(a)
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
) -> tuple[np.ndarray | None, float]:
    """The candidate path (N, 2) with the largest worst clearance (m), and that clearance.

    Against the nE platforms: positions (nE, 2), planning radii (nE,), speeds and gains (nE,).
    """
    paths = candidate_paths(p0, v0, dt, N, speed_max, accel_max)  # (H, N, 2)
    starts = np.concatenate([np.broadcast_to(p0, (len(paths), 1, 2)), paths[:, :-1]], axis=1)
    centres, margins = predict_platforms(positions, reach_speeds, threat_speeds, gains, starts, dt)
    clear = np.hypot(*np.moveaxis(paths[:, None] - centres, -1, 0)) - radii[:, None] - margins
    before = paths[:, -2] if N > 1 else np.broadcast_to(p0, paths[:, -1].shape)  # N = 1: p_1 alone
    coast = paths[:, -1] + ESCAPE_TIME_S * (paths[:, -1] - before) / dt  # (H, 2)
    coast_clear = (np.hypot(*np.moveaxis(coast[:, None] - centres[:, :, -1], -1, 0))
                   - radii - margins[:, -1] - threat_speeds * ESCAPE_TIME_S)  # (H, nE)
    worst = np.minimum(clear.min(axis=(1, 2), initial=np.inf),
                       coast_clear.min(axis=1, initial=np.inf))
    worst = np.where(np.isnan(worst), -np.inf, worst)
    best = int(np.argmax(worst))  # the first of the best
    if not worst[best] > -np.inf:
        return None, -np.inf
    return paths[best], float(worst[best])
