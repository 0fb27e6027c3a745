"""The three planners behind one interface, selected by name."""

from .base import EnemyObservation, MpcPlanner, Plan, PlannerSetup
from .closed_loop import ClosedLoopPlanner
from .minmax import MinMaxPlanner
from .nominal import NominalPlanner

PLANNERS: dict[str, type[MpcPlanner]] = {
    "nominal": NominalPlanner,
    "closed_loop": ClosedLoopPlanner,
    "minmax": MinMaxPlanner,
}


def make_planner(mode: str, setup: PlannerSetup) -> MpcPlanner:
    """Build the planner called ``mode`` (nominal | closed_loop | minmax)."""
    try:
        return PLANNERS[mode](setup)
    except KeyError:
        raise ValueError(f"mode: expected one of {', '.join(PLANNERS)}, got {mode!r}") from None


__all__ = ["EnemyObservation", "MpcPlanner", "Plan", "PlannerSetup", "PLANNERS", "make_planner",
           "NominalPlanner", "ClosedLoopPlanner", "MinMaxPlanner"]
