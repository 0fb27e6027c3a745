"""Where the terminal set is centred: the target, or the nearest point where the set fits (ch. 10).

The thesis (chapter 10) notes that the target may lie where no terminal set satisfies the range
constraints, and proposes moving it temporarily into the admissible region. The rule here:

* the set fits at a centre c when, for every platform j (centre c_j, planning radius r_j), the
  set's position projection lies beyond the tangent at the disc's point nearest c:
  sqrt(n_j' Q_pp n_j) <= dist(c, c_j) - r_j, n_j = (c - c_j) / dist(c, c_j), Q_pp the position
  block of Pi^-1 (the set cannot shrink instead: with a disturbance its smallest invariant scale
  is within a few per cent of itself, :func:`.terminal_check.rpi_scale_min`);
* when it does not fit at the target, the centre is the nearest point to the target outside
  every disc of radius r_j + rho, rho = sqrt(lambda_max(Q_pp)) the set's largest position
  extent: there it fits whatever the direction. The nearest point outside a union of discs is
  the target itself, the target pushed radially out of one disc, or a crossing of two circles;
  all are tried, the nearest one outside every disc wins;
* the real target is restored at the first step at which the set fits around it again.
"""

from __future__ import annotations

import math

import numpy as np

#: A moved centre is placed this far (m) beyond the enlarged discs, so rounding cannot put it on
#: a boundary.
MOVE_CLEARANCE_M = 1e-6


def fits(Q_pos: np.ndarray, centre: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> bool:
    """Whether the set centred at ``centre`` (2,) m keeps beyond every platform's tangent row.

    ``Q_pos`` (2, 2) the position block of Pi^-1 (m^2), centres (nE, 2) m, radii (nE,) m.
    """
    centres = np.asarray(centres, float).reshape(-1, 2)
    if not len(centres):
        return True
    d = np.asarray(centre, float) - centres
    dist = np.hypot(d[:, 0], d[:, 1])
    room = dist - np.asarray(radii, float)
    if np.any(room <= 0):
        return False
    n = d / dist[:, None]
    return bool(np.all(np.sqrt(np.einsum("ji,ik,jk->j", n, Q_pos, n)) <= room))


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


def terminal_centre(target: np.ndarray, Q_pos: np.ndarray, centres: np.ndarray,
                    radii: np.ndarray) -> np.ndarray:
    """The set's centre (2,) m by the rule of this module.

    The target when the set fits around it, else the nearest point outside every disc enlarged
    by the set's largest position extent.
    """
    target = np.asarray(target, float)
    if fits(Q_pos, target, centres, radii):
        return target.copy()
    rho = math.sqrt(float(np.max(np.linalg.eigvalsh(Q_pos))))
    return nearest_outside(target, centres, np.asarray(radii, float) + rho)
