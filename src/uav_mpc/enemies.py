"""Enemy defence system (4.2-4.3): static platforms and mobile pursuers in activation layers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scenario import EnemyConfig


@dataclass
class Platform:
    """One air-defence platform's true state. Positions (2,) m, velocity (2,) m/s."""

    config: EnemyConfig
    position: np.ndarray
    velocity: np.ndarray
    active: bool = False

    @property
    def id(self) -> str:
        """The platform's unique name."""
        return self.config.id

    @property
    def range(self) -> float:
        """True firing range r_e (m)."""
        return self.config.range

    @property
    def planning_radius(self) -> float:
        """r'_e = r_e + buffer (m), the radius the planner avoids."""
        return self.config.range + self.config.buffer

    @property
    def mobile(self) -> bool:
        """Whether the platform can move (speed_max > 0)."""
        return self.config.speed_max > 0

    @property
    def reach_speed(self) -> float:
        """Speed (m/s) at which it can close in now: speed_max while pursuing, else 0."""
        return self.config.speed_max if self.active else 0.0


class DefenceSystem:
    """Layered defences around the target.

    A layer activates (and stays active) once the UAV (in a fleet: the first UAV) is inside its
    radius around the target; from then on its mobile platforms pursue (each the UAV nearest
    to it) with the saturated proportional law v_e = sat_{speed_max}(K_e (p_uav - p_e)) (4.2),
    integrated with the sample time.
    """

    def __init__(self, enemies: tuple[EnemyConfig, ...], layers: tuple[float, ...],
                 target: np.ndarray):
        self.layers = layers
        self.target = np.asarray(target, float)
        self.platforms = [Platform(e, e.position.copy(), np.zeros(2)) for e in enemies]

    def step(self, uav: np.ndarray, dt: float) -> None:
        """Advance every platform by dt (s) given the UAV position (2,) at the step's start.

        A fleet passes every flying UAV's position (M, 2): a layer activates on the first UAV
        inside it, and each pursuer pursues the UAV nearest to it (4.2 with that UAV's p_uav;
        ties to the first listed).
        """
        uavs = np.asarray(uav, float).reshape(-1, 2)
        if not len(uavs):
            for p in self.platforms:
                p.velocity = np.zeros(2)
            return
        dist = min(float(np.linalg.norm(u - self.target)) for u in uavs)
        for p in self.platforms:
            p.active = p.active or dist <= self.layers[p.config.layer - 1]
            if not (p.active and p.mobile):
                p.velocity = np.zeros(2)
                continue
            chased = uavs[int(np.argmin(np.linalg.norm(uavs - p.position, axis=1)))]
            v = p.config.pursuit_gain * (chased - p.position)
            speed = float(np.hypot(*v))
            if speed > p.config.speed_max:
                v *= p.config.speed_max / speed
            p.velocity = v
            p.position = p.position + v * dt
