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

import math

import numpy as np

from .assumptions import PLANT_SUBSTEPS, SPEED_FLOOR


def _unicycle_rhs(s: tuple[float, ...], u0: float, u1: float) -> tuple[float, ...]:
    """(4.1) with (4.3): d/dt [x, y, th, v] for Cartesian acceleration (u0, u1).

    Python floats: the plant runs PLANT_SUBSTEPS RK4 sub-steps per sample step, in the
    simulator's step of the lockstep chain (math's sin and cos are numpy's, bit for bit, here).
    """
    _, _, th, v = s
    c, sn = math.cos(th), math.sin(th)
    v_turn = max(abs(v), SPEED_FLOOR) * (1.0 if v >= 0 else -1.0)
    return v * c, v * sn, (-u0 * sn + u1 * c) / v_turn, u0 * c + u1 * sn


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
        u0, u1 = float(accel[0]), float(accel[1])
        s = tuple(self.s.tolist())
        for _ in range(substeps):
            k1 = _unicycle_rhs(s, u0, u1)
            k2 = _unicycle_rhs(tuple(a + 0.5 * h * b for a, b in zip(s, k1)), u0, u1)
            k3 = _unicycle_rhs(tuple(a + 0.5 * h * b for a, b in zip(s, k2)), u0, u1)
            k4 = _unicycle_rhs(tuple(a + h * b for a, b in zip(s, k3)), u0, u1)
            s = tuple(a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))
        state = np.array(s)
        state[2] = (state[2] + np.pi) % (2 * np.pi) - np.pi
        self.s = state
