"""The planner's set-up: the fields that do not change during a mission, each with its rule.

:data:`FIELD_RULES` is the one table of what each field accepts (ranges from :mod:`..rules`);
:class:`PlannerSetup` checks every field against it when built.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..assumptions import ESTIMATION_KAPPA, SCP_MAX_SOLVES, TIME_BUDGET_FRACTION
from ..rules import (
    CONSTRAINT_CONSTRUCTIONS,
    DEFLECTION,
    DEFLECTION_TRIGGER_DEG,
    HORIZON,
    INFEASIBLE_POLICIES,
    MINMAX_METHODS,
    NONNEGATIVE,
    OPTIONAL_POSITIVE,
    POSITIVE,
    PROPAGATIONS,
    ROUTES,
    SAFETY_FILTERS,
    TERMINALS,
    TRIGGER,
    Rule,
    one_of,
)
from ..scenario import Scenario
from .qp import QP_SOLVERS


def _point(v) -> bool:
    return np.shape(v) == (2,) and bool(np.all(np.isfinite(v)))


@dataclass(frozen=True)
class PlannerSetup:
    """Everything a planner needs that does not change during a mission.

    Units: dt s, speed m/s, accel and disturbance bound m/s^2 per axis, angles degrees,
    target (2,) m ENU.
    """

    dt: float
    horizon: int
    q: float
    r: float
    speed_max: float
    accel_max: float
    target: np.ndarray
    deflection_deg: float = 0.0
    deflection_trigger_deg: float = DEFLECTION_TRIGGER_DEG
    disturbance_bound: float = 0.0
    solver: str = "daqp"
    minmax_method: str = "tau_qp"  # how minmax solves its relaxation: tau_qp (fast) | sdp (exact reference); minmax.py
    propagation: str = "closed_loop"  # disturbance propagation of minmax: closed_loop | open_loop
    time_budget: float | None = None  # s per planning step; None: TIME_BUDGET_FRACTION dt
    blas_threads: int | None = 1  # BLAS threads while planning (None: leave BLAS alone); threads.py
    estimation_kappa: float = ESTIMATION_KAPPA  # kappa of the estimation-error tightening
    constraints: str = "along_plan"  # enemy half-planes: along_plan | thesis (5.14-5.16)
    on_infeasible: str = "keep_out"  # hard problem infeasible: keep_out | push_through
    scp_max_solves: int = SCP_MAX_SOLVES  # solves per step of the along-plan linearisation
    route: str = "graph"  # goal layer above the horizon: graph (route.py) | none (the target)
    # The aircraft's envelope (rows/envelope.py): 0 / None leave a row out (the thesis's unicycle).
    speed_min: float = 0.0  # m/s, least airspeed along the track
    air_speed_max: float | None = None  # m/s, most airspeed along the track
    accel_normal_max: float | None = None  # m/s^2, normal to the track (the bank limit)
    accel_forward_max: float | None = None  # m/s^2, along the track (full thrust)
    accel_brake_max: float | None = None  # m/s^2, against the track (idle and drag)
    jerk_max: float | None = None  # m/s^3 per axis: |du| <= jerk_max dt (the roll rate)
    wind: np.ndarray = field(default_factory=lambda: np.zeros(2))  # (2,) m/s ENU, steady, air moves to
    # safety filter: reachable (safety.py) | none (the plan as solved); None: reachable with a
    # route, none without one (the thesis's planner flies as the thesis's)
    safety: str | None = None
    terminal: str = "none"  # terminal constraint: none | ellipsoid (rows/terminal.py, chapter 8)

    def __post_init__(self):
        """Check every field against its rule (:data:`FIELD_RULES`); raise ValueError naming it."""
        for name in FIELD_RULES:
            reason = self.problem(name, getattr(self, name))
            if reason:
                raise ValueError(f"{name}: {reason}")

    @staticmethod
    def problem(name: str, value) -> str | None:
        """Why ``value`` is not valid for the field ``name`` (``expected ..., got ...``), or None."""
        return FIELD_RULES[name].reason(value)

    @property
    def budget_s(self) -> float:
        """The time budget of one step (s): ``time_budget``, else TIME_BUDGET_FRACTION dt."""
        return TIME_BUDGET_FRACTION * self.dt if self.time_budget is None else self.time_budget

    @classmethod
    def from_scenario(cls, s: Scenario, **overrides) -> "PlannerSetup":
        """The set-up of scenario ``s``, with ``overrides`` (None values ignored) replacing fields."""
        p = s.planner
        # uav.speed_max is the airspeed limit: in wind the ground speed reaches it plus the wind
        wind = float(np.hypot(*s.wind.velocity))
        air_max = s.uav.speed_max if wind > 0 or s.plant.model != "unicycle" else None
        fields = dict(dt=p.dt, horizon=p.horizon, q=p.q, r=p.r, speed_max=s.uav.speed_max + wind,
                      air_speed_max=air_max,
                      accel_max=s.uav.accel_max, target=np.asarray(s.target.position, float),
                      deflection_deg=p.deflection_deg, deflection_trigger_deg=p.deflection_trigger_deg,
                      disturbance_bound=s.disturbance_bound, time_budget=p.time_budget,

                      estimation_kappa=p.estimation_kappa, constraints=p.constraints,
                      on_infeasible=p.on_infeasible, route=p.route, terminal=p.terminal,
                      **s.uav.envelope(),
                      wind=s.wind.velocity)
        fields.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**fields)


#: The rule of each PlannerSetup field.
FIELD_RULES: dict[str, Rule] = {
    "dt": POSITIVE, "horizon": HORIZON, "q": POSITIVE, "r": POSITIVE, "speed_max": POSITIVE,
    "accel_max": POSITIVE, "target": Rule("two finite numbers (m)", _point),
    "deflection_deg": DEFLECTION, "deflection_trigger_deg": TRIGGER,
    "disturbance_bound": NONNEGATIVE, "solver": one_of(QP_SOLVERS),
    "minmax_method": one_of(MINMAX_METHODS), "propagation": one_of(PROPAGATIONS),
    "time_budget": Rule("None or a finite number of seconds > 0", lambda v: v is None or POSITIVE.holds(v)),
    "blas_threads": Rule("None or an integer >= 1",
                         lambda v: v is None or (isinstance(v, int) and not isinstance(v, bool) and v >= 1)),
    "estimation_kappa": NONNEGATIVE, "constraints": one_of(CONSTRAINT_CONSTRUCTIONS),
    "on_infeasible": one_of(INFEASIBLE_POLICIES),
    "scp_max_solves": Rule("an integer >= 1", lambda v: isinstance(v, int) and v >= 1),
    "route": one_of(ROUTES), "speed_min": NONNEGATIVE, "air_speed_max": OPTIONAL_POSITIVE,
    "accel_normal_max": OPTIONAL_POSITIVE, "accel_forward_max": OPTIONAL_POSITIVE,
    "accel_brake_max": OPTIONAL_POSITIVE, "jerk_max": OPTIONAL_POSITIVE,
    "wind": Rule("two finite numbers (m/s)", _point), "safety": Rule(
        f"None or one of {', '.join(SAFETY_FILTERS)}", lambda v: v is None or v in SAFETY_FILTERS),
    "terminal": one_of(TERMINALS),
}

