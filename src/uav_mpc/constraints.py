"""Linear constraints of the planners.

Enemy half-planes (5.11-5.17), the speed polygon and the acceleration box.

Every constraint is a half-plane on one part of the extended state, ``a . s <= b`` with ``a``
a unit vector (no slopes, so any geometry, vertical lines included, is well defined).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .assumptions import DEFLECTION_DEFAULT_SIDE, SPEED_POLYGON_SIDES
from .rules import DEFLECTION_TRIGGER_DEG


@dataclass(frozen=True)
class HalfPlane:
    """The set {p : normal . p <= offset} with ``normal`` (2,) a unit vector."""

    normal: np.ndarray
    offset: float

    def contains(self, p: np.ndarray, tol: float = 0.0) -> bool:
        """Whether the point p (2,) m is in the half-plane, up to ``tol`` (m)."""
        return float(self.normal @ p) <= self.offset + tol


def _rotate(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def tangent_halfplane(uav: np.ndarray, centre: np.ndarray, radius: float,
                      deflection: float = 0.0) -> HalfPlane:
    """Half-plane tangent to the circle (centre, radius) at the point nearest the UAV (5.12-5.14).

    The outward unit normal n = (uav - centre) / |uav - centre| replaces the slope m_e' of
    (5.11); the tangent point is p = centre + radius n (5.13) and the UAV must stay on the far
    side: n . s >= n . p, written as (-n) . s <= -(n . centre + radius). A non-zero
    ``deflection`` (rad) rotates the tangent point about the centre (5.17). If the UAV sits on
    the centre the normal is taken along +x (any unit vector is as good).
    """
    d = uav - centre
    dist = float(np.hypot(*d))
    n = d / dist if dist > 0 else np.array([1.0, 0.0])
    if deflection:
        n = _rotate(n, deflection)
    return HalfPlane(-n, -(float(n @ centre) + radius))


@dataclass
class EnemyConstraintBuilder:
    """Builds the enemy half-planes each step, with head-on deflection and sticky sides.

    Parameters
    ----------
    deflection : float
        theta_d (rad); 0 disables deflection.
    trigger : float
        Deflect when the heading and the bearing to the platform differ by less than this (rad).
    sides : dict
        Platform id -> +1 (counter-clockwise) or -1, chosen the first time a platform triggers
        and kept for the mission so the plan does not chatter between the two sides.
    """

    deflection: float = 0.0
    trigger: float = np.deg2rad(DEFLECTION_TRIGGER_DEG)
    sides: dict[str, int] = field(default_factory=dict)

    def angle(self, uav: np.ndarray, velocity: np.ndarray, enemy_id: str,
              centre: np.ndarray) -> float:
        """The deflection (rad, signed by the platform's side) the UAV's motion triggers, or 0."""
        return float(self.angles(uav, velocity, [enemy_id], np.asarray(centre, float)[None])[0])

    def angles(self, uav: np.ndarray, velocity: np.ndarray, enemy_ids: list[str],
               centres: np.ndarray) -> np.ndarray:
        """The deflection of each platform, ids (nE,) at centres (nE, 2): (nE,) rad, 0 = none.

        A platform triggers when the UAV heads at it within the trigger angle; its side is the
        side of the heading it lies on, chosen the first time it triggers (:attr:`sides`).
        """
        out = np.zeros(len(enemy_ids))
        speed = float(np.hypot(*velocity))
        if self.deflection <= 0 or speed <= 0 or not len(enemy_ids):
            return out
        bearing = np.asarray(centres, float) - uav  # (nE, 2)
        dist = np.hypot(bearing[:, 0], bearing[:, 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            cosang = (velocity[0] * bearing[:, 0] + velocity[1] * bearing[:, 1]) / (speed * dist)
        heading_at = (dist > 0) & (np.arccos(np.clip(cosang, -1.0, 1.0)) < self.trigger)
        for j in np.flatnonzero(heading_at):
            if enemy_ids[j] not in self.sides:
                cross = velocity[0] * bearing[j, 1] - velocity[1] * bearing[j, 0]
                self.sides[enemy_ids[j]] = int(np.sign(cross)) or DEFLECTION_DEFAULT_SIDE
            out[j] = self.sides[enemy_ids[j]] * self.deflection
        return out

    def build(self, uav: np.ndarray, velocity: np.ndarray, enemy_id: str, centre: np.ndarray,
              radius: float) -> HalfPlane:
        """The half-plane for one platform of planning radius r'_e = range + buffer (m)."""
        plain = tangent_halfplane(uav, centre, radius)
        angle = self.angle(uav, velocity, enemy_id, centre)
        if not angle:
            return plain
        deflected = tangent_halfplane(uav, centre, radius, angle)
        # Never deflect so far that the UAV's own position becomes infeasible.
        return deflected if deflected.contains(uav) else plain


def along_plan_normals(uav: np.ndarray, ref: np.ndarray, centres: np.ndarray, radii: np.ndarray,
                       angles: np.ndarray) -> np.ndarray:
    """Outward normals of the tangent half-planes along a reference path (SCP).

    Parameters
    ----------
    uav : (2,) current position (m).  ref : (N, 2) reference positions p_1..p_N (m).
    centres : (nE, N, 2) predicted platform centres (m).  radii : (nE, N) radii to avoid (m).
    angles : (nE,) deflection of each platform (rad, 0 = none), applied at the steps whose
        deflected half-plane still holds the UAV's current position (5.17).

    Returns (nE, N, 2) unit vectors n_jk from centre to the tangent point; the constraint is
    n_jk . p_k >= n_jk . c_jk + r_jk. Step k uses the direction to the reference point while
    that point is outside the disc; from the first one inside (an infeasible reference) it keeps
    the previous step's direction, starting from the direction to the UAV (the thesis's normal).
    """
    nE, N = radii.shape
    d0 = uav - centres[:, 0]  # (nE, 2)
    dist0 = np.hypot(d0[:, 0], d0[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        start = np.where((dist0 > 0)[:, None], d0 / dist0[:, None], np.array([1.0, 0.0]))
        d = ref[None] - centres  # (nE, N, 2)
        dist = np.hypot(d[..., 0], d[..., 1])
        unit = d / dist[..., None]
    # Steps up to the first reference point inside its disc follow the reference; later ones hold.
    held = np.logical_or.accumulate(~(dist > radii), axis=1)
    last = np.maximum.accumulate(np.where(held, -1, np.arange(N)), axis=1)  # (nE, N)
    # (nE, N, 2): n[j, k] = unit[j, last[j, k]]
    n = unit[np.arange(nE)[:, None], np.maximum(last, 0)]
    n = np.where((last >= 0)[..., None], n, start[:, None, :])
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    rot = np.stack([c * n[..., 0] - s * n[..., 1], s * n[..., 0] + c * n[..., 1]], axis=-1)
    to_uav = uav - centres
    keeps = rot[..., 0] * to_uav[..., 0] + rot[..., 1] * to_uav[..., 1] >= radii
    return np.where(((angles != 0)[:, None] & keeps)[..., None], rot, n)


def speed_polygon(speed_max: float,
                  sides: int = SPEED_POLYGON_SIDES) -> tuple[np.ndarray, np.ndarray]:
    """Polygon inscribed in the speed circle |v| <= speed_max: rows a_i . v <= b_i.

    Returns normals (sides, 2) and offsets (sides,); vertices lie on the circle, so every
    feasible velocity respects the limit (edges at speed_max cos(pi/sides)).
    """
    ang = 2 * np.pi * (np.arange(sides) + 0.5) / sides
    normals = np.column_stack([np.cos(ang), np.sin(ang)])
    return normals, np.full(sides, speed_max * np.cos(np.pi / sides))


def accel_box(accel_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis acceleration limit |u_x|, |u_y| <= accel_max as four rows a_i . u <= b_i."""
    normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    return normals, np.full(4, accel_max)
