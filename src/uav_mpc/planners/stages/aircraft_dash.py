"""Aircraft dash: a banked turn onto the target, flown as the plan once the filter certifies it.

An aircraft turns on a radius of s^2 / a_n (about 140 m for a J3Cub at 33 m/s and 0.8 of its
bank limit): the MPC's short horizon and its quadratic cost on the distance do not ask for the
target's disc itself, and a first pass that misses it by a few metres leaves the target inside
the turning circle, where steering at it only circles it. This stage, for an aircraft with a
rate-limited filter (``uav.jerk_max``; the unicycle has :class:`.dash.Dash`), flies dashes from
the step's estimate (:func:`..dash_turns.fly_dashes`: the escapes' banked-turn law aimed at the
target, each after a hold towards one of AIRCRAFT_DASH_HOLDS_DEG for one of
AIRCRAFT_DASH_HOLDS_S, the pure pursuit first: the holds are the loops back onto a target
missed) and keeps those that pass within AIRCRAFT_DASH_PASS_M of the target. The quickest to
arrive whose whole way to the target the safety filter certifies (every state outside every
platform's reachable disc, then a certified escape from its arrival: :func:`..safety.certify`
taking all of it) and that the aircraft can fly (:meth:`..rows.envelope.EnvelopeRows.flyable`)
is the step's plan (status ``dash``), checked once more by :class:`.safety.Safety` as every
plan is; else the MPC plans the step. So a dash never enters a range the filter would not let
a plan enter: what the filter covers is unchanged.
"""

from __future__ import annotations

import importlib

import numpy as np

from ...assumptions import (
    AIRCRAFT_DASH_AFTER_S,
    AIRCRAFT_DASH_HOLDS_DEG,
    AIRCRAFT_DASH_HOLDS_S,
    AIRCRAFT_DASH_LONGEST_S,
    AIRCRAFT_DASH_PASS_M,
    AIRCRAFT_DASH_REACH_M,
    AIRCRAFT_DASH_TRIES,
)
from ...model import POS
from ..safety import escape_margins, prefix_airspeeds, prefix_ok
from ..step import StepData
from .dash import fly_dash
from .safety import Safety


class AircraftDash:
    """Runs first: flies a certified banked dash onto the target when one is found."""

    def __init__(self, planner):
        self.planner = planner
        self.safety: Safety | None = None
        self.escapes = None  # the filter's escapes of a rate-limited aircraft, once found
        self._found = False
        self._flying: tuple[np.ndarray, int] | None = None  # the dash flown: hold, steps left
        self._candidates = (np.zeros((0, 2)), np.zeros(0, np.int64))  # the last step's holds
        if planner.setup.jerk_max is not None:  # an aircraft: its compiled dashes loaded now,
            importlib.import_module("..dash_turns", __package__)  # not at a mission's step

    def _ready(self) -> bool:
        """Whether the planner's filter is an aircraft's (rate-limited escapes).

        Found on the first step (the stages are all made by then); the dashes' code was
        imported, and so compiled, when the planner was built.
        """
        if self._found:
            return self.escapes is not None
        self._found = True
        p = self.planner
        self.safety = next((stage for stage in p.stages if isinstance(stage, Safety)), None)
        filt = None if self.safety is None else self.safety.filter
        if filt is None or filt.escapes.jerk is None:
            return False
        from ..dash_turns import fly_dashes  # numba: imported by an aircraft's planner only

        self.escapes, self._fly, s = filt.escapes, fly_dashes, p.setup
        ang = np.radians(np.asarray(AIRCRAFT_DASH_HOLDS_DEG, float))
        self._turns = np.concatenate([[0.0], np.repeat(ang, len(AIRCRAFT_DASH_HOLDS_S))])
        held = np.tile(np.round(np.asarray(AIRCRAFT_DASH_HOLDS_S, float) / s.dt), len(ang))
        self._holds = np.concatenate([[0], held]).astype(np.int64)  # (C,) steps
        self._steps = max(int(np.ceil(AIRCRAFT_DASH_LONGEST_S / s.dt)), s.horizon + 1)
        self._after = int(np.ceil(AIRCRAFT_DASH_AFTER_S / s.dt))  # flown on past the target
        self._every = max(int(round(AIRCRAFT_DASH_AFTER_S / s.dt / 4)), 1)
        return True

    def _run(self, x: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The dashes (:func:`..dash_turns.fly_dashes`) from x (6,): states, arrivals, steps.

        While a dash is flown, the first is its continuation: its hold heading for the hold
        steps it has left (then the target), so that a loop back chosen is flown round rather
        than its hold started again each step.
        """
        e, s = self.escapes, self.planner.setup
        air = x[2:4] - e.wind
        c, n = np.cos(self._turns), np.sin(self._turns)
        speed = float(np.hypot(*air))
        unit = air / speed if speed > 1e-9 else np.array([1.0, 0.0])
        holds = np.column_stack([c * unit[0] - n * unit[1], n * unit[0] + c * unit[1]])
        steps = self._holds
        if self._flying is not None:
            holds = np.vstack([self._flying[0], holds])
            steps = np.concatenate([[self._flying[1]], steps])
        self._candidates = holds, steps
        return self._fly(np.asarray(x, float), np.asarray(e.wind, float),
                         np.asarray(target, float), holds, steps, s.dt,
                         float(e.jerk), float(e.a_n), float(e.speed_max), float(e.accel_max),
                         float(max(e.speed_min, 1e-3)), float(e.a_f * s.dt), self._steps,
                         s.horizon, self._after, AIRCRAFT_DASH_PASS_M)

    def run(self, step: StepData) -> None:
        """End the step with a certified dash onto the target, when one is found."""
        safety = self.safety if self._ready() else None
        if safety is None or not step.enemies or not np.all(np.isfinite(step.x)):
            return
        p, s = self.planner, self.planner.setup
        if np.hypot(*(s.target - step.x[POS])) > AIRCRAFT_DASH_REACH_M:
            self._flying = None
            return
        X, arrive, flown = self._run(step.x, s.target)
        order = np.argsort(np.where(arrive > 0, arrive, np.iinfo(np.int64).max), kind="stable")
        order = order[:int(np.count_nonzero(arrive > 0))]
        if self._flying is not None:  # the dash flown first, while it still arrives
            order = np.concatenate([[0], order[order != 0]]) if arrive[0] > 0 else order
        self._flying = None
        reach, margin = safety._reach(step)
        envelope = p.rows.get("envelope")
        checks = 0
        for c in order:
            states, k = X[c, :flown[c] + 1], int(arrive[c])
            last = prefix_ok(states[1:, :2], states[0, :2], s.dt, reach, self.escapes.speed_max,
                             margin)
            if envelope is not None:
                last = min(last, envelope.flyable(states))
            top = prefix_airspeeds(states, self.escapes)
            for end in range(k, last + 1, self._every):  # an escape from its arrival on
                worst, _ = escape_margins(states[end, :2], states[end, 2:4], end * s.dt, reach,
                                          self.escapes, margin, states[end, 4:6],
                                          float(top[end]))
                if worst.max() >= margin:
                    holds, steps = self._candidates
                    self._flying = holds[c], max(int(steps[c]) - 1, 0)
                    fly_dash(p, step, states, end, safety)
                    return
                checks += 1
                if checks >= AIRCRAFT_DASH_TRIES:
                    return
