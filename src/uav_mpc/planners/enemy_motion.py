"""Platforms over the horizon: where each one will be, and how far it may be off.

Static and dormant platforms stay where they are (a static one exactly; a dormant mobile one
with the margin below, as it may wake up within the horizon). An active pursuer follows its pursuit
law v_e = sat_{speed_max}(K_e (p_uav - p_e)) (4.2) against the UAV's reference path, integrated
with the sample time as the defences do; the law's error (the UAV will not fly the reference
exactly, the gain is the scenario's) is covered by a reach margin that grows at the pursuer's
speed limit for PURSUIT_MARGIN_TIME_S and is then held.
"""

from __future__ import annotations

import numpy as np

from ..assumptions import PURSUIT_MARGIN_TIME_S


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
    if len(chasing):  # all pursuers (and paths) at once, the N steps in sequence, x and y stacked
        n = len(chasing)
        c = np.broadcast_to(positions[chasing].T, (*batch, 2, n))  # (..., 2, nC)
        vm, gain = vmax[chasing], np.asarray(gains, float)[chasing]
        at = np.moveaxis(path, -2, 0)[..., None]  # (N, ..., 2, 1): the UAV at the start of step k
        out = np.empty((N, *batch, 2, n))
        for k in range(N):
            v = gain * (at[k] - c)
            # v_e saturated at vm, with speed |v_e| as the defences integrate it (np.hypot)
            scale = np.minimum(vm / np.maximum(np.hypot(v[..., 0, :], v[..., 1, :]), 1e-12), 1.0)
            c = out[k] = c + dt * v * scale[..., None, :]
        b = len(batch)  # out (N, ..., 2, nC) -> (..., nC, N, 2)
        centres[..., chasing, :, :] = out.transpose(*range(1, b + 1), b + 2, 0, b + 1)
    return centres, reach_margins(threat_speeds, dt, N)


def reach_margins(threat_speeds: np.ndarray, dt: float, horizon: int) -> np.ndarray:
    """Reach margins (nE, N) m at steps 1..N: threat speed x min(k dt, PURSUIT_MARGIN_TIME_S)."""
    t = dt * np.arange(1, horizon + 1)
    return (np.asarray(threat_speeds, float)[:, None]
            * np.minimum(t, PURSUIT_MARGIN_TIME_S)[None, :])
