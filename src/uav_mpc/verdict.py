"""Why a mission ended: one rule for the headless loop and for the ROS stack.

The clock ends a mission at the target (``reached_target``) or at ``max_time``
(:mod:`.clock`). A mission that ran out of time is reported ``no_safe_path`` instead when some
step had no safe plan to the target (:func:`unsafe_step`): its hard problem had no solution
and the planner flew the least-exposed plan (``relaxed``), the safety filter flew its escape
(``escape``), or the route found no way to the target and fled from the platforms
(``flee``, :mod:`.planners.route`) or led the pursuers off it (``lure``).
:func:`uav_mpc.simulation.simulate` applies it to the plans it flies; the planner node tracks
it over its plans and reports it in its diagnostics, from which the recording's mission log
(``uav-mpc launch``) applies it to the simulator's end.
"""

from __future__ import annotations

from .clock import MAX_TIME
from .planners.plan import Plan
from .planners.route import FLEE, LURE

NO_SAFE_PATH = "no_safe_path"
#: Plan statuses of a step that had no safe plan to the target.
UNSAFE_STATUSES = ("relaxed", "escape")
#: Key of the planner's diagnostic value that says whether some step had no safe plan so far.
DIAGNOSTIC_KEY = "no_safe_path"


def unsafe_step(plan: Plan) -> bool:
    """Whether ``plan`` was no safe plan: its status relaxed or escape, its route fled or lured."""
    return plan.status in UNSAFE_STATUSES or plan.route in (FLEE, LURE)


def end_reason(end: str, unsafe: bool) -> str:
    """The end reason reported for a mission that ended for ``end`` (:mod:`.clock`).

    ``no_safe_path`` if it ran out of time (``max_time``) after an unsafe step, else ``end``.
    """
    return NO_SAFE_PATH if end == MAX_TIME and unsafe else end
