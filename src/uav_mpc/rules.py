"""The rules a planner's settings obey, each written once.

The scenario parser (:mod:`uav_mpc.scenario`), :class:`uav_mpc.planners.PlannerSetup` and the
planner node's parameter checks all use these; none of them restates a range.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Callable

from .assumptions import MAX_HORIZON

#: Planner modes, in the order the thesis introduces them (chapters 5, 6, 7).
MODES = ("nominal", "closed_loop", "minmax")
#: How minmax solves its relaxation: the exact SDP reference or the fast tau-QP (minmax.py).
MINMAX_METHODS = ("sdp", "tau_qp")
#: Disturbance propagation of minmax over the horizon.
PROPAGATIONS = ("closed_loop", "open_loop")
#: Enemy half-planes: along the plan with predicted pursuers, or the thesis's tangent
#: at the current position held over the horizon (5.14-5.16).
CONSTRAINT_CONSTRUCTIONS = ("along_plan", "thesis")
#: When no plan keeps out: fly the least-exposed one, or relax and push through towards
#: the target as the thesis does.
INFEASIBLE_POLICIES = ("keep_out", "push_through")
#: The goal the MPC steers to: a tangent-graph route around the platforms (planners/route.py),
#: or the target itself as the thesis does.
ROUTES = ("graph", "none")
#: The safety filter: a plan is flown only while an escape from where it leads is certified
#: against every platform's reachable disc (planners/safety.py), or none.
SAFETY_FILTERS = ("reachable", "none")
#: Terminal constraint of chapter 8: none (the thesis's flights), or the last predicted error in
#: the robustly invariant set E_P once the target is within the horizon's reach (terminal.py).
TERMINALS = ("none", "ellipsoid")
#: Head-on deflection is applied when the UAV heading is within this angle of the direction to
#: the platform (thesis sec. 5.2: 22.5 deg, "obtained through trial and error").
DEFLECTION_TRIGGER_DEG = 22.5


@dataclass(frozen=True)
class Rule:
    """A check on one value: ``holds(value)``, and ``expected``, a valid value in words."""

    expected: str
    holds: Callable[[Any], bool]

    def reason(self, value: Any) -> str | None:
        """None if ``value`` obeys the rule, else ``expected ..., got ...``."""
        try:
            ok = bool(self.holds(value))
        except (TypeError, ValueError):
            ok = False
        return None if ok else f"expected {self.expected}, got {value!r}"


def one_of(names: tuple[str, ...]) -> Rule:
    """The rule "one of ``names``"."""
    return Rule(f"one of {', '.join(names)}", lambda v: v in names)


def _number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


POSITIVE = Rule("a finite number > 0", lambda v: _number(v) and v > 0)
OPTIONAL_POSITIVE = Rule("None or a finite number > 0",
                         lambda v: v is None or (_number(v) and v > 0))
NONNEGATIVE = Rule("a finite number >= 0", lambda v: _number(v) and v >= 0)
#: Head-on deflection angle (deg, 0 = off).
DEFLECTION = Rule("degrees in [0, 90)", lambda v: _number(v) and 0 <= v < 90)
TRIGGER = Rule("degrees in [0, 180]", lambda v: _number(v) and 0 <= v <= 180)
HORIZON = Rule(f"an integer in [1, {MAX_HORIZON}]",
               lambda v: _number(v) and int(v) == v and 1 <= v <= MAX_HORIZON)
MODE = one_of(MODES)
#: How a fleet arrives: paced to one agreed time (docs/fleet.md), or each UAV as fast as it can.
FLEET_ARRIVALS = ("together", "any")
#: A fleet UAV's id names its ROS namespace /<id> and its output folder.
FLEET_ID = Rule("a name of letters, digits and _, starting with a letter (a ROS namespace)",
                lambda v: isinstance(v, str) and v[:1].isalpha() and v.isascii()
                and v.replace("_", "").isalnum())
