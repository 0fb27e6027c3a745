"""Platform screening: enemy rows the UAV cannot reach within the horizon are dropped.

Reach. Under the zero-order hold p_{j+1} = p_j + dt (v_j + v_{j+1}) / 2 exactly, and every plan
keeps the predicted velocities v_1..v_N inside the speed polygon (hard rows, never softened), so

    |p_k - p_0| <= D_k = dt (|v_0| / 2 + (k - 1/2) max(speed_max, |v_0|)),   k = 1..N.

A row n . p_k <= c (|n| = 1, c already shifted for a pursuer's reach and tightened for the
robust planner) is therefore implied by the hard rows when n . p_0 + D_k <= c: dropping it
leaves the feasible set, hence the plan, unchanged (hard or relaxed: such a row never needs
slack). A platform all of whose rows are implied adds no row at all. With 50-100 platforms most
are far away, and the QPs shrink from thousands of rows to the few that can bind.

Speed rows. The same holds for the speed polygon: v_k = v_0 + dt (u_0 + ... + u_{k-1}) with
every |u_j| <= accel_max per axis (the acceleration rows, hard), so a . v_k <= b is implied when
a . v_0 + k dt accel_max |a|_1 <= b (:func:`reachable_speed_rows`): cruising near the speed
limit, the rows behind the UAV's velocity over the first steps, up to half of them at dt 0.2 s.
A QP's set-up costs about 0.5 us per row (DAQP's update), its warm-started solve 10-40 us.

Platforms first. Building a platform's along-plan rows (its prediction, normals, tightening)
costs more than solving with them, so :func:`far_platforms` drops, before any of that, the
platforms whose rows would all be implied by a bound that needs none of it: a platform now at
distance d whose centre moves at most s_k by step k, with normals from its centre towards
reference points within R of p_0, turned by at most |angle| (the deflection), has

    n_k . (p_0 - c_k) >= d_k cos(asin(R / d_k) + |angle|),   d_k = d - s_k.

If that exceeds the largest right-hand side its rows can have, by PLATFORM_SCREEN_MARGIN_M,
the full row test drops every one of its rows too: the plan is the same, to the bit.
"""

from __future__ import annotations

import numpy as np

#: A row is kept unless implied with this much room (m): rounding never drops a binding row.
SCREEN_MARGIN_M = 1.0e-6
#: A platform is dropped before its rows are built only with this much room (m): the bound of
#: :func:`far_platforms` and the row test never disagree by rounding.
PLATFORM_SCREEN_MARGIN_M = 1.0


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


def far_platforms(position: np.ndarray, centres: np.ndarray, drift: np.ndarray, spread: float,
                  angles: np.ndarray, radii: np.ndarray, need: np.ndarray) -> np.ndarray:
    """Mask (nE,) of the platforms none of whose along-plan rows the UAV can touch.

    Parameters
    ----------
    position : (2,) the UAV's position p_0 (m).
    centres : (nE, 2) the platforms' centres now (m).
    drift : (nE, N) how far each centre may move by step k = 1..N (m).
    spread : the farthest reference point from p_0 (m).
    angles : (nE,) the deflection of each platform's normals (rad).
    radii : (nE, N) the disc each reference point must keep out of (m): radius + reach margin.
    need : (nE, N) the most each row can ask of n_k . (p_0 - c_k) (m): radius, margins, every
        tightening and the reach D_k (the escape row's, coast included, at step N).

    Notes
    -----
    A platform is far when, at every step, the bound of the module docstring exceeds ``need`` by
    PLATFORM_SCREEN_MARGIN_M and no reference point can lie in its disc (d_k - R > radii_k, so
    its normals follow the reference, :func:`..constraints.along_plan_normals`).
    """
    d = np.hypot(*(position - centres).T)[:, None] - drift  # (nE, N), a lower bound of |p_0 - c_k|
    with np.errstate(invalid="ignore", divide="ignore"):
        turn = np.arcsin(np.clip(spread / d, 0.0, 1.0)) + np.abs(angles)[:, None]
        low = np.where((d > 0) & (turn < np.pi / 2), d * np.cos(np.minimum(turn, np.pi / 2)),
                       -np.inf)
    return np.all((low >= need + PLATFORM_SCREEN_MARGIN_M) & (d - spread > radii), axis=1)


def reachable_speed_rows(normals: np.ndarray, steps: np.ndarray, bounds: np.ndarray,
                         velocity: np.ndarray, dt: float, accel_max: float) -> np.ndarray:
    """Mask (R,) of the static rows to keep: the speed rows a . v_k <= b the UAV can touch.

    Every row that is not a speed row is kept.

    normals (R, 2) the rows' velocity normals a, steps (R,) their step k (0: not a speed row,
    kept), bounds (R,) their b (m/s, tightened), velocity (2,) v_0 m/s, dt s, accel_max m/s^2.
    """
    reach = normals @ velocity + steps * (dt * accel_max) * np.abs(normals).sum(axis=1)
    return (steps == 0) | ~(reach <= bounds - SCREEN_MARGIN_M)  # kept unless shown implied (NaN)
