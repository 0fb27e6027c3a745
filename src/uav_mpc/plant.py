"""The true aircraft: the unicycle (4.1) driven through the exact dynamic-extension map (4.3).

The planner commands a Cartesian acceleration u (2,) m/s^2; the plant turns it into forward
acceleration and turn rate, v' = u1 cos(th) + u2 sin(th), th' = (-u1 sin(th) + u2 cos(th)) / v,
and integrates (x, y, th, v) with RK4 sub-steps under a zero-order hold. ``v`` is the signed
forward speed: a commanded stop brakes through zero like the double integrator does. While |v|
stays above ``SPEED_FLOOR`` this reproduces the double integrator exactly (up to integration
error); below it the turn rate divides by the floor instead of |v|, so a lateral acceleration
commanded at near-zero speed is only partly achieved (the map (4.3) is singular at v = 0).
"""

from __future__ import annotations

import numpy as np

from .assumptions import PLANT_SUBSTEPS, SPEED_FLOOR


def _unicycle_rhs(s: np.ndarray, u: np.ndarray) -> np.ndarray:
    """(4.1) with (4.3): d/dt [x, y, th, v] for Cartesian acceleration u."""
    _, _, th, v = s
    c, sn = np.cos(th), np.sin(th)
    v_turn = max(abs(v), SPEED_FLOOR) * (1.0 if v >= 0 else -1.0)
    return np.array([v * c, v * sn, (-u[0] * sn + u[1] * c) / v_turn, u[0] * c + u[1] * sn])


class UnicyclePlant:
    """Unicycle state ``s`` = [x, y, heading (rad, ENU from +x), signed forward speed (m/s)]."""

    def __init__(self, position: np.ndarray, velocity: np.ndarray, heading_if_still: float = 0.0):
        speed = float(np.hypot(*velocity))
        heading = float(np.arctan2(velocity[1], velocity[0])) if speed > 0 else heading_if_still
        self.s = np.array([position[0], position[1], heading, speed], dtype=float)

    @property
    def position(self) -> np.ndarray:
        """Position (2,) m."""
        return self.s[:2].copy()

    @property
    def velocity(self) -> np.ndarray:
        """Cartesian velocity (2,) m/s."""
        return self.s[3] * np.array([np.cos(self.s[2]), np.sin(self.s[2])])

    def step(self, accel: np.ndarray, dt: float, substeps: int = PLANT_SUBSTEPS) -> None:
        """Hold the Cartesian acceleration (2,) m/s^2 for dt seconds."""
        h = dt / substeps
        s = self.s
        for _ in range(substeps):
            k1 = _unicycle_rhs(s, accel)
            k2 = _unicycle_rhs(s + 0.5 * h * k1, accel)
            k3 = _unicycle_rhs(s + 0.5 * h * k2, accel)
            k4 = _unicycle_rhs(s + h * k3, accel)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        s[2] = (s[2] + np.pi) % (2 * np.pi) - np.pi
        self.s = s
