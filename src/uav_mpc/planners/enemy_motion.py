"""Platforms over the horizon: where each one will be, and how far it may be off.

Static and dormant platforms stay where they are (a static one exactly; a dormant mobile one
with the margin below, as it may wake up within the horizon). An active pursuer follows its pursuit
law v_e = sat_{speed_max}(K_e (p_uav - p_e)) (4.2) against the UAV's reference path, integrated
with the sample time as the defences do; the law's error (the UAV will not fly the reference
exactly, the gain is the scenario's) is covered by a reach margin that grows at the pursuer's
speed limit for PURSUIT_MARGIN_TIME_S and is then held.

The pursuit law's N steps are a sequence (each from where the last one ended), compiled
(numba, :func:`_pursue`): the same arithmetic in the same order as the law on arrays, so the
same numbers, without the ~6 array operations per step (a ringed minmax step asked for it
once per problem build, in the route and in the escapes: ~0.13 ms each on arrays, 9 platforms,
N = 20). numba compiles it when this module is first imported in a fresh install (cached
beside it, as :mod:`.turns`), not inside a mission's step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import float64, njit

from ..assumptions import PURSUIT_MARGIN_TIME_S


@njit(cache=True)
def _pursue(start: np.ndarray, vmax: np.ndarray, gain: np.ndarray, path: np.ndarray, dt: float,
            out: np.ndarray) -> None:
    """The pursuit law (4.2) integrated along each of H paths: ``out`` (H, n, N, 2) m.

    start (n, 2) m the pursuers' positions, vmax (n,) m/s their speed limits, gain (n,) 1/s,
    path (H, N, 2) m the UAV at the start of each step. Pursuer j's velocity over step k is
    v = gain_j (p_k - c) scaled to at most vmax_j (its speed as np.hypot gives it), and
    c <- c + dt v.
    """
    for h in range(path.shape[0]):
        for j in range(start.shape[0]):
            cx, cy = start[j, 0], start[j, 1]
            for k in range(path.shape[1]):
                vx = gain[j] * (path[h, k, 0] - cx)
                vy = gain[j] * (path[h, k, 1] - cy)
                scale = min(vmax[j] / max(math.hypot(vx, vy), 1e-12), 1.0)
                cx = cx + dt * vx * scale
                cy = cy + dt * vy * scale
                out[h, j, k, 0] = cx
                out[h, j, k, 1] = cy


def predict_platforms(
    positions: np.ndarray,
    reach_speeds: np.ndarray,
    threat_speeds: np.ndarray,
    gains: np.ndarray,
    uav_path: np.ndarray,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted centres and reach margins of nE platforms at prediction steps 1..N.

    Parameters
    ----------
    positions : (nE, 2) current positions (m).
    reach_speeds : (nE,) speed limit of each active pursuer, 0 for static or inactive (m/s).
    threat_speeds : (nE,) speed at which the margin grows (m/s): >= reach_speeds; a dormant
        mobile platform stays where it is but may wake up and close in at its top speed.
    gains : (nE,) pursuit gains K_e (1/s).
    uav_path : (N, 2) the UAV's reference positions p_0..p_{N-1} (m): the pursuer's move over
        step k is decided by the UAV's position at its start; or (H, N, 2), H paths at once.
    dt : sample time (s).

    Returns centres (nE, N, 2) m, or (H, nE, N, 2) for H paths, and margins (nE, N) m.
    """
    path = np.asarray(uav_path, float)
    batch, N = path.shape[:-2], path.shape[-2]
    positions = np.asarray(positions, float)
    vmax = np.asarray(reach_speeds, float)
    # a static or dormant one stays
    centres = np.broadcast_to(positions[:, None, :], (*batch, len(positions), N, 2)).copy()
    chasing = np.flatnonzero(vmax > 0)
    if len(chasing):  # every pursuer along every path (compiled)
        paths = np.ascontiguousarray(path.reshape(-1, N, 2))
        out = np.empty((len(paths), len(chasing), N, 2))
        _pursue(np.ascontiguousarray(positions[chasing]), vmax[chasing],
                np.asarray(gains, float)[chasing], paths, float(dt), out)
        centres[..., chasing, :, :] = out.reshape(*batch, len(chasing), N, 2)
    return centres, reach_margins(threat_speeds, dt, N)


def reach_margins(threat_speeds: np.ndarray, dt: float, horizon: int) -> np.ndarray:
    """Reach margins (nE, N) m at steps 1..N: threat speed x min(k dt, PURSUIT_MARGIN_TIME_S)."""
    t = dt * np.arange(1, horizon + 1)
    return (np.asarray(threat_speeds, float)[:, None]
            * np.minimum(t, PURSUIT_MARGIN_TIME_S)[None, :])


# Compiled (or loaded from numba's cache) when this module is imported, for the contiguous
# float64 arrays predict_platforms passes: not inside a mission's first step.
_pursue.compile((float64[:, ::1], float64[::1], float64[::1], float64[:, :, ::1], float64,
                 float64[:, :, :, ::1]))
