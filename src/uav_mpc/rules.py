"""The rules a planner's settings obey, each written once, and the table of planner keys.

The scenario parser (:mod:`uav_mpc.scenario`), :class:`uav_mpc.planners.PlannerSetup` and the
planner node's parameter checks all use these; none of them restates a range.
:data:`PLANNER_KEYS` is the one table of a scenario file's ``planner:`` keys: each key's rule,
default and type; the parser, the scenario's writer and the planner's set-up read it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Callable

from .assumptions import ESTIMATION_KAPPA, MAX_HORIZON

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
        except (TypeError, ValueError, OverflowError):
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
OPTIONAL_SECONDS = Rule("None or a finite number of seconds > 0",
                        lambda v: v is None or POSITIVE.holds(v))


def _integer(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


COUNT = Rule("an integer >= 1", lambda v: _integer(v) and v >= 1)
OPTIONAL_COUNT = Rule("None or an integer >= 1", lambda v: v is None or COUNT.holds(v))
#: The prediction horizon N (steps); the text also says "integer >= 1" as a count's does.
HORIZON = Rule(f"an integer in [1, {MAX_HORIZON}] (an integer >= 1, at most {MAX_HORIZON})",
               lambda v: COUNT.holds(v) and v <= MAX_HORIZON)
MODE = one_of(MODES)
#: How a fleet arrives: paced to one agreed time (docs/fleet.md), or each UAV as fast as it can.
FLEET_ARRIVALS = ("together", "any")
#: A fleet UAV's id names its ROS namespace /<id> and its output folder.
FLEET_ID = Rule("a name of letters, digits and _, starting with a letter (a ROS namespace)",
                lambda v: isinstance(v, str) and v[:1].isalpha() and v.isascii()
                and v.replace("_", "").isalnum())

#: A key without a default: the file must give it.
REQUIRED = object()


@dataclass(frozen=True)
class Key:
    """One ``planner:`` key of a scenario file.

    ``rule`` its values obey, ``default`` when the file leaves it out (:data:`REQUIRED`: it may
    not; None: unset, the planner decides), ``kind`` the Python type it is read as; a written
    scenario leaves a key that is not ``always_written`` out at its default.
    """

    rule: Rule
    default: Any = REQUIRED
    kind: type = float
    always_written: bool = True

    @property
    def required(self) -> bool:
        """Whether a file must give the key."""
        return self.default is REQUIRED

    @property
    def neutral(self) -> Any:
        """What stands in for a bad value, so later checks stay silent (the default if any)."""
        if not self.required and self.default is not None:
            return self.default
        return {float: math.nan, int: 1, str: ""}[self.kind]


#: The ``planner:`` keys of a scenario file, in the order a scenario is written.
PLANNER_KEYS: dict[str, Key] = {
    "mode": Key(MODE, kind=str),
    "horizon": Key(HORIZON, kind=int),
    "dt": Key(POSITIVE),
    "q": Key(POSITIVE),
    "r": Key(POSITIVE),
    "deflection_deg": Key(DEFLECTION, 0.0),
    "deflection_trigger_deg": Key(TRIGGER, DEFLECTION_TRIGGER_DEG),
    "disturbance_bound": Key(NONNEGATIVE, None),  # m/s^2 per axis; None: noise.process_bound
    "time_budget": Key(OPTIONAL_SECONDS, None),  # s per step; None: TIME_BUDGET_FRACTION dt
    "estimation_kappa": Key(NONNEGATIVE, ESTIMATION_KAPPA),
    "constraints": Key(one_of(CONSTRAINT_CONSTRUCTIONS), "along_plan", str),
    "on_infeasible": Key(one_of(INFEASIBLE_POLICIES), "keep_out", str),
    "route": Key(one_of(ROUTES), "graph", str),
    "terminal": Key(one_of(TERMINALS), "none", str, always_written=False),
}
