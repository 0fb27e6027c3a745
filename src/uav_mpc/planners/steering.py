"""The goal of each step: the route's waypoint above the horizon, or the target.

The planner tracks one goal per step (the position part of its reference state x_ref). With a
route (:class:`.route.Route`, ``setup.route`` not ``none``) the goal is the route's: the
platforms are its discs, their planning radii widened by the robust planner's tube (the widest
worst-case position deviation over the horizon), so the route keeps the tube out of the ranges
too. The route's search for the next step runs after the command went out
(:meth:`Steering.prepare`), against the platforms as they will be then; the next step only
checks that choice from its own estimate (:meth:`.route.Route.steer`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model import POS, VEL
from .enemy_motion import predict_platforms
from .observation import EnemyObservation
from .route import Discs, Route
from .setup import PlannerSetup


class Steering:
    """A planner's goal layer: the route (or none) and the platforms it last steered by.

    Parameters
    ----------
    setup : the planner's set-up (target, speed and acceleration limits, ``route``, dt).
    tube : m, the widest worst-case position deviation over the horizon (0: no tightening).

    Attributes
    ----------
    route : the :class:`.route.Route`, or None (``route: none``: the goal is the target).
    seen : the platforms of the last step steered, and ``seen_from`` (2,) m, the UAV's
        position then (the defaults of :meth:`prepare`, which takes their discs and ids as
        that step made them: ``seen_discs``, None while no step steered by a route).
    """

    def __init__(self, setup: PlannerSetup, tube: float):
        self.setup = setup
        self.tube = tube
        self.route = (None if setup.route == "none"
                      else Route(setup.target, setup.speed_max, setup.accel_max))
        self.seen: list[EnemyObservation] = []
        self.seen_from = np.zeros(2)
        self.seen_discs: tuple[Discs, tuple[str, ...]] | None = None

    @property
    def kind(self) -> str:
        """How the last goal was chosen (:mod:`.route`: direct | route | flee | dash | lure).

        "" without a route.
        """
        return "" if self.route is None else self.route.kind

    def goal(self, x: np.ndarray, enemies: list[EnemyObservation], t: float) -> np.ndarray:
        """The goal (2,) m of the step at mission time t s from the estimate x (6,)."""
        self.seen, self.seen_from, self.seen_discs = enemies, x[POS].copy(), None
        if self.route is None or not enemies:
            return self.setup.target
        discs, ids = self.seen_discs = self.discs(enemies), tuple(e.id for e in enemies)
        return self.route.steer(x[POS], x[VEL], discs, t, ids)

    def prepare(self, x_next: np.ndarray | None, enemies: list[EnemyObservation] | None,
                t_next: float) -> None:
        """The route's goal for the step at mission time ``t_next`` s from state x_next (6,).

        ``enemies`` as they will be then; None: the platforms of the last step with each
        active pursuer moved one step by its pursuit law (4.2) towards the UAV's position
        then. Without a route, platforms or state, nothing is prepared.
        """
        seen = self.seen if enemies is None else enemies
        if self.route is None or not seen or x_next is None:
            return
        if enemies is None and self.seen_discs is not None:
            discs, ids = self.seen_discs
        else:
            discs, ids = self.discs(seen), tuple(e.id for e in seen)
        if enemies is None:  # where the pursuers will be at the next step
            centres, _ = predict_platforms(discs.centres, discs.chasing, discs.speeds, discs.gains,
                                           self.seen_from[None], self.setup.dt)
            discs = replace(discs, centres=centres[:, 0])
        x_next = np.asarray(x_next, float)
        self.route.prepare(x_next[POS], x_next[VEL], discs, t_next, ids)

    def discs(self, enemies: list[EnemyObservation]) -> Discs:
        """The platforms as the route sees them (planning radii widened by the tube)."""
        return Discs(np.array([e.position for e in enemies], float),
                     np.array([e.radius for e in enemies], float) + self.tube,
                     np.array([e.threat_speed for e in enemies], float),
                     np.array([e.reach_speed for e in enemies], float),
                     np.array([e.pursuit_gain for e in enemies], float))
