"""Where the terminal set is centred: the target, or the nearest point where the set fits (ch. 10).

The thesis (chapter 10) notes that the target may lie where no terminal set satisfies the range
constraints, and proposes moving it temporarily into the admissible region. The rule here:

* the set fits at a centre c when, for every platform j (centre c_j, planning radius r_j), the
  set's position projection lies beyond the tangent at the disc's point nearest c:
  s sqrt(n_j' Q_pp n_j) <= |c - c_j| - r_j, n_j = (c - c_j) / |c - c_j|, for a scale s in
  [s_min, 1] of the set (Q_pp the position block of Pi^-1; s_min from
  :func:`.terminal_check.rpi_scale_min`: every such scale is robustly invariant);
* when it does not fit at the target, the centre is the nearest point to the target outside
  every disc of radius r_j + s_min rho, rho = sqrt(lambda_max(Q_pp)) the set's largest position
  extent: there the smallest certified scale fits whatever the direction. The nearest point
  outside a union of discs is the target itself, the target pushed radially out of one disc,
  or a crossing of two circles; all are tried, the nearest one outside every disc wins;
* the real target is restored at the first step at which the set fits around it again.
"""

from __future__ import annotations

import math

import numpy as np

#: A moved centre is placed this far (m) beyond the enlarged discs, so rounding cannot put it on
#: a boundary.
MOVE_CLEARANCE_M = 1e-6


def fit_scale(Q_pos: np.ndarray, centre: np.ndarray, centres: np.ndarray,
              radii: np.ndarray) -> float:
    """The largest scale s (<= 1) of the set whose range rows hold at ``centre``.

    -inf when the centre is inside a disc.

    ``Q_pos`` (2, 2) the position block of Pi^-1 (m^2), centres (nE, 2) m, radii (nE,) m.
    """
    centres = np.asarray(centres, float).reshape(-1, 2)
    if not len(centres):
        return 1.0
    d = np.asarray(centre, float) - centres
    dist = np.hypot(d[:, 0], d[:, 1])
    room = dist - np.asarray(radii, float)
    if np.any(room <= 0):
        return -math.inf
    n = d / dist[:, None]
    extent = np.sqrt(np.einsum("ji,ik,jk->j", n, Q_pos, n))
    return float(min(1.0, np.min(room / extent)))


def nearest_outside(point: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """The nearest point (2,) to ``point`` outside every disc (centres (nE, 2), radii (nE,))."""
    point = np.asarray(point, float)
    centres = np.asarray(centres, float).reshape(-1, 2)
    radii = np.asarray(radii, float) + MOVE_CLEARANCE_M
    candidates = [point]
    for c, r in zip(centres, radii):
        d = point - c
        dist = float(np.hypot(*d))
        u = d / dist if dist > 0 else np.array([1.0, 0.0])
        candidates.append(c + (r + MOVE_CLEARANCE_M) * u)
    for i in range(len(centres)):
        for j in range(i + 1, len(centres)):
            candidates.extend(_crossings(centres[i], radii[i] + MOVE_CLEARANCE_M,
                                         centres[j], radii[j] + MOVE_CLEARANCE_M))
    cand = np.array(candidates)
    gaps = np.hypot(cand[:, None, 0] - centres[None, :, 0], cand[:, None, 1] - centres[None, :, 1])
    outside = np.all(gaps >= radii[None], axis=1) if len(centres) else np.ones(len(cand), bool)
    cand = cand[outside]
    return cand[int(np.argmin(np.hypot(*(cand - point).T)))].copy()


def _crossings(c1: np.ndarray, r1: float, c2: np.ndarray, r2: float) -> list[np.ndarray]:
    """The points where two circles cross (0 or 2)."""
    d = c2 - c1
    dist = float(np.hypot(*d))
    if dist == 0 or dist > r1 + r2 or dist < abs(r1 - r2):
        return []
    a = (r1**2 - r2**2 + dist**2) / (2 * dist)
    h = math.sqrt(max(r1**2 - a**2, 0.0))
    mid = c1 + a * d / dist
    perp = np.array([-d[1], d[0]]) / dist
    return [mid + h * perp, mid - h * perp]


def terminal_centre(target: np.ndarray, Q_pos: np.ndarray, s_min: float, centres: np.ndarray,
                    radii: np.ndarray) -> tuple[np.ndarray, float]:
    """The set's centre by the rule of this module, and the scale that fits there.

    Returns (centre (2,) m, scale in [s_min, 1]): the target when the set fits around it,
    else the nearest point outside every disc enlarged by s_min times the set's largest
    position extent.
    """
    target = np.asarray(target, float)
    s = fit_scale(Q_pos, target, centres, radii)
    if s >= s_min:
        return target.copy(), s
    rho = math.sqrt(float(np.max(np.linalg.eigvalsh(Q_pos))))
    centre = nearest_outside(target, centres, np.asarray(radii, float) + s_min * rho)
    return centre, max(fit_scale(Q_pos, centre, centres, radii), s_min)
