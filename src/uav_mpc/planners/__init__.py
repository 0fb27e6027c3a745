"""The three planners behind one interface, selected by name."""

from ..rules import MODE, MODES
from .base import EnemyObservation, MpcPlanner, Plan, PlannerSetup
from .closed_loop import ClosedLoopPlanner
from .minmax import MinMaxPlanner
from .nominal import NominalPlanner

#: Planner class by mode; the modes themselves are listed once, in uav_mpc.rules.MODES.
PLANNERS: dict[str, type[MpcPlanner]] = {
    cls.name: cls for cls in (NominalPlanner, ClosedLoopPlanner, MinMaxPlanner)}
if tuple(PLANNERS) != MODES:
    raise ImportError(f"planner classes {tuple(PLANNERS)} do not implement the modes {MODES}")


def make_planner(mode: str, setup: PlannerSetup) -> MpcPlanner:
    """Build the planner called ``mode`` (nominal | closed_loop | minmax)."""
    try:
        return PLANNERS[mode](setup)
    except KeyError:
        raise ValueError(f"mode: {MODE.reason(mode)}") from None


__all__ = ["EnemyObservation", "MpcPlanner", "Plan", "PlannerSetup", "PLANNERS", "make_planner",
           "NominalPlanner", "ClosedLoopPlanner", "MinMaxPlanner"]
