"""The planning step as a pipeline: row builders, then stages, over one :class:`.step.StepData`.

Each :meth:`.base.MpcPlanner.plan` call makes one step's data (the estimate, the platforms, the
covariance, the goal), builds its problem from :data:`ROW_BUILDERS` (each adds the rows of one
constraint family; the rows are stacked in this order) and runs :data:`STAGES` in order until
one of them ends the step (``step.end(plan)``, as the fallback does) or none is left; the
step's plan is then ``step.plan``. Both lists hold classes, each built once per planner as
``Cls(planner)`` (it may precompute the maps it needs there).

How to add a constraint family: write a module under ``rows/`` with a class that has a ``name``
(the key of ``planner.rows``), ``__init__(self, planner)`` and ``rows(self, step) ->
RowBlock`` (A (m, 2N) in the decision vector v, b (m,) in error coordinates; ``soft=True``
with margins, steps and owners if a relaxation may enter them, as the ranges), and add the class
to :data:`ROW_BUILDERS`. Hard rows go before the soft ones.

How to add a stage: write a module under ``stages/`` with a class that has
``__init__(self, planner)`` and ``run(self, step) -> None`` (read ``step``; set ``step.best``,
``step.relaxed`` or ``step.cut`` before :class:`.stages.extract.Extract`, replace ``step.plan``
after it, or call ``step.end(plan)`` to end the step), and add the class to
:data:`STAGES` where it must run. A stage that acts only in some cases returns at once in the
others (see :class:`.stages.escape.Escape`).
"""

from __future__ import annotations

from .rows.envelope import EnvelopeRows
from .rows.pace import PaceRows
from .rows.ranges import RangeRows
from .rows.separation import SeparationRows
from .rows.static import StaticRows
from .rows.terminal import TerminalRows
from .stages.aircraft_dash import AircraftDash
from .stages.dash import Dash
from .stages.escape import Escape
from .stages.extract import Extract
from .stages.keep_out import KeepOut
from .stages.push_through import PushThrough
from .stages.safety import Safety
from .stages.solve import Solve
from .stages.terminal import TerminalGoal, TerminalRelease

#: The constraint families of the step's problem, in the order their rows are stacked.
ROW_BUILDERS = (
    StaticRows,  # speed polygon and acceleration box (5.9-5.10), hard
    EnvelopeRows,  # a fixed-wing aircraft's airspeed, bank, thrust and rate limits, hard
    SeparationRows,  # a fleet: the other UAVs' plans as moving discs, hard (none alone)
    PaceRows,  # a fleet arriving together: the speed towards the goal capped, hard (none alone)
    TerminalRows,  # the last predicted error in the terminal set (chapter 8), hard, when due
    RangeRows,  # the platforms' planning radii (5.14-5.16 or along the plan), soft
)

#: The stages of a step, in the order they run; Extract sets the plan (Dash, when it flies one).
STAGES = (
    Dash,  # a certified dash through the target is flown: the dash itself, checked by Safety
    AircraftDash,  # an aircraft: a certified banked dash onto the target, checked by Safety
    TerminalGoal,  # planner.terminal: the goal the terminal set's centre, once within reach
    Solve,  # the hard problem, re-linearised about its solution
    TerminalRelease,  # the terminal constraint met, or dropped for this step and solved again
    Escape,  # infeasible: once more about the best escape manoeuvre
    KeepOut,  # still none, on_infeasible=keep_out: the plan that enters least
    PushThrough,  # still none, on_infeasible=push_through: the thesis's L1 relaxation
    Extract,  # the command from the best solution, else the fallback (which ends the step)
    Safety,  # the plan only while an escape from where it leads is certified, else the escape
)
