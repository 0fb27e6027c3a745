"""Platform screening: enemy rows the UAV cannot reach within the horizon are dropped.

Reach. Under the zero-order hold p_{j+1} = p_j + dt (v_j + v_{j+1}) / 2 exactly, and every plan
keeps the predicted velocities v_1..v_N inside the speed polygon (hard rows, never softened), so

    |p_k - p_0| <= D_k = dt (|v_0| / 2 + (k - 1/2) max(speed_max, |v_0|)),   k = 1..N.

A row n . p_k <= c (|n| = 1, c already shifted for a pursuer's reach and tightened for the
robust planner) is therefore implied by the hard rows when n . p_0 + D_k <= c: dropping it
leaves the feasible set, hence the plan, unchanged (hard or relaxed: such a row never needs
slack). A platform all of whose rows are implied adds no row at all. With 50-100 platforms most
are far away, and the QPs shrink from thousands of rows to the few that can bind.
"""

from __future__ import annotations

import numpy as np

#: A row is kept unless implied with this much room (m): rounding never drops a binding row.
SCREEN_MARGIN_M = 1.0e-6


def reach_distances(velocity: np.ndarray, speed_max: float, dt: float, horizon: int) -> np.ndarray:
    """D_k (N,) m: how far the predicted position p_k can be from p_0, for k = 1..N."""
    v0 = float(np.hypot(*velocity))
    k = np.arange(1, horizon + 1)
    return dt * (0.5 * v0 + (k - 0.5) * max(speed_max, v0))


def reachable_rows(normals: np.ndarray, bounds: np.ndarray, position: np.ndarray,
                   reach: np.ndarray) -> np.ndarray:
    """Mask (nE, N) of the rows n_jk . p_k <= bounds[j, k] the UAV at ``position`` (2,) can touch.

    normals (nE, 2) unit, one per platform, or (nE, N, 2), one per platform and step (the
    along-plan half-planes); bounds (nE, N) m, the right-hand sides with every shift and
    tightening applied; reach (N,) from :func:`reach_distances`.
    """
    projection = normals @ position
    if projection.ndim == 1:
        projection = projection[:, None]
    return projection + reach[None, :] > bounds - SCREEN_MARGIN_M
