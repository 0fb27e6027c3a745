"""The result of one planning step."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model import NU


@dataclass(frozen=True)
class Plan:
    """One planning step's result.

    Attributes
    ----------
    u : (2,) acceleration command to apply from now (m/s^2, ENU).
    du : (2,) its increment over the previous input.
    path : (N, 2) predicted positions p_1..p_N (m).
    cost : the optimal objective (for minmax the worst-case bound t), NaN on fallback.
    status : optimal | deadline (a plan that keeps out, returned when the step's time budget ran
        out: minmax's best valid bound, or the last along-plan linearisation) | relaxed (the hard
        problem had no solution: the least-exposed plan, or the thesis's push-through with
        ``on_infeasible='push_through'``) | fallback (the tail of the last solved plan, or the
        clamped K_cl feedback when there is none) | escape (the safety filter found no escape
        certified from where the plan leads: the command is the filter's escape, :mod:`.safety`)
        | dash (the route's certified dash through the target, flown as the plan without a
        solve and checked by the filter, :mod:`.stages.dash`).
    solve_ms : wall time of the whole step: constraint build, solve, extraction (ms).
    slack : largest enemy-constraint slack used (m), 0 unless relaxed.
    v : (2N,) the decision vector (dU for nominal, G for closed_loop and minmax).
    inputs : (N, 2) planned accelerations u_0..u_{N-1} (m/s^2, ENU), u_0 = ``u`` before clamping.
    solves : QP problems solved this step (along-plan re-linearisations, keep-out stages).
    goal : (2,) the point the step steered to (m, ENU): the target, or the route's goal.
    route : how that goal was chosen (:mod:`.route`: direct | route | flee | dash | lure), ""
        without a route.
    terminal : the terminal constraint this step (:mod:`.stages.terminal`): met (the plan ends in
        the terminal set about ``goal``, the set's centre), dropped (due, but no plan met it:
        flown without), "" (not due, or off).
    terminal_centre : (2,) m, the terminal set's centre when it was due (the target, or where it
        was moved, chapter 10), else None.
    """

    u: np.ndarray
    du: np.ndarray
    path: np.ndarray
    cost: float
    status: str
    solve_ms: float
    slack: float = 0.0
    v: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inputs: np.ndarray = field(default_factory=lambda: np.zeros((0, NU)))
    solves: int = 0
    goal: np.ndarray | None = None
    route: str = ""
    terminal: str = ""
    terminal_centre: np.ndarray | None = None

