"""The planner's set-up: the fields that do not change during a mission, each with its rule.

:data:`FIELD_RULES` is the one table of what each field accepts (ranges from :mod:`..rules`);
:class:`PlannerSetup` checks every field against it when built. The fields a scenario file sets
(:data:`FROM_FILE`) take their rule and default from :data:`..rules.PLANNER_KEYS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..assumptions import SCP_MAX_SOLVES, TIME_BUDGET_FRACTION
from ..rules import (
    COUNT,
    MINMAX_METHODS,
    NONNEGATIVE,
    OPTIONAL_COUNT,
    OPTIONAL_POSITIVE,
    PLANNER_KEYS,
    POSITIVE,
    PROPAGATIONS,
    SAFETY_FILTERS,
    Rule,
    one_of,
)
from ..scenario import Scenario
from .qp import QP_SOLVERS


def _point(v) -> bool:
    return np.shape(v) == (2,) and bool(np.all(np.isfinite(v)))


#: The set-up fields a scenario file's ``planner:`` section sets, by the same name.
FROM_FILE = ("dt", "horizon", "q", "r", "deflection_deg", "deflection_trigger_deg",
             "time_budget", "estimation_kappa", "constraints", "on_infeasible", "route",
             "terminal")


def _default(name: str):
    return PLANNER_KEYS[name].default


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
    deflection_deg: float = _default("deflection_deg")
    deflection_trigger_deg: float = _default("deflection_trigger_deg")
    disturbance_bound: float = 0.0
    solver: str = "daqp"
    # how minmax solves its relaxation: tau_qp (fast) | sdp (exact reference); minmax.py
    minmax_method: str = "tau_qp"
    propagation: str = "closed_loop"  # disturbance propagation of minmax: closed_loop | open_loop
    # s per step; None: TIME_BUDGET_FRACTION dt
    time_budget: float | None = _default("time_budget")
    # BLAS threads while planning (None: leave BLAS alone); threads.py
    blas_threads: int | None = 1
    estimation_kappa: float = _default("estimation_kappa")  # kappa of the estimation tightening
    # enemy half-planes: along_plan | thesis (5.14-5.16)
    constraints: str = _default("constraints")
    on_infeasible: str = _default("on_infeasible")  # no plan keeps out: keep_out | push_through
    scp_max_solves: int = SCP_MAX_SOLVES  # solves per step of the along-plan linearisation
    route: str = _default("route")  # goal layer above the horizon: graph (route.py) | none
    # The aircraft's envelope (rows/envelope.py): 0 / None leave a row out (the thesis's unicycle).
    speed_min: float = 0.0  # m/s, least airspeed along the track
    air_speed_max: float | None = None  # m/s, most airspeed along the track
    accel_normal_max: float | None = None  # m/s^2, normal to the track (the bank limit)
    accel_forward_max: float | None = None  # m/s^2, along the track (full thrust)
    accel_brake_max: float | None = None  # m/s^2, against the track (idle and drag)
    jerk_max: float | None = None  # m/s^3 per axis: |du| <= jerk_max dt (the roll rate)
    roll_lag_s: float | None = None  # s: the aircraft's roll lag (the safety filter's escapes)
    # (2,) m/s ENU, steady, air moves to
    wind: np.ndarray = field(default_factory=lambda: np.zeros(2))
    # safety filter: reachable (safety.py) | none (the plan as solved); None: reachable with a
    # route, none without one (the thesis's planner flies as the thesis's)
    safety: str | None = None
    terminal: str = _default("terminal")  # none | ellipsoid (rows/terminal.py, chapter 8)

    def __post_init__(self):
        """Check every field against its rule (:data:`FIELD_RULES`); raise ValueError naming it."""
        for name in FIELD_RULES:
            reason = self.problem(name, getattr(self, name))
            if reason:
                raise ValueError(f"{name}: {reason}")

    @staticmethod
    def problem(name: str, value) -> str | None:
        """Why ``value`` is not valid for the field ``name`` (``expected ..., got ...``).

        None when it is valid.
        """
        return FIELD_RULES[name].reason(value)

    @property
    def budget_s(self) -> float:
        """The time budget of one step (s): ``time_budget``, else TIME_BUDGET_FRACTION dt."""
        return TIME_BUDGET_FRACTION * self.dt if self.time_budget is None else self.time_budget

    @classmethod
    def from_scenario(cls, s: Scenario, **overrides) -> "PlannerSetup":
        """The set-up of scenario ``s``, ``overrides`` (None values ignored) replacing fields."""
        fields = {k: getattr(s.planner, k) for k in FROM_FILE}
        # uav.speed_max is the airspeed limit: in wind the ground speed reaches it plus the wind
        wind = float(np.hypot(*s.wind.velocity))
        air_max = s.uav.speed_max if wind > 0 or s.plant.model != "unicycle" else None
        fields.update(speed_max=s.uav.speed_max + wind, air_speed_max=air_max,
                      accel_max=s.uav.accel_max, target=np.asarray(s.target.position, float),
                      disturbance_bound=s.disturbance_bound, **s.uav.envelope(),
                      wind=s.wind.velocity)
        fields.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**fields)


#: The rule of each PlannerSetup field.
FIELD_RULES: dict[str, Rule] = {
    **{k: PLANNER_KEYS[k].rule for k in FROM_FILE},
    "speed_max": POSITIVE, "accel_max": POSITIVE,
    "target": Rule("two finite numbers (m)", _point),
    "disturbance_bound": PLANNER_KEYS["disturbance_bound"].rule, "solver": one_of(QP_SOLVERS),
    "minmax_method": one_of(MINMAX_METHODS), "propagation": one_of(PROPAGATIONS),
    "blas_threads": OPTIONAL_COUNT, "scp_max_solves": COUNT,
    "speed_min": NONNEGATIVE, "air_speed_max": OPTIONAL_POSITIVE,
    "accel_normal_max": OPTIONAL_POSITIVE, "accel_forward_max": OPTIONAL_POSITIVE,
    "accel_brake_max": OPTIONAL_POSITIVE, "jerk_max": OPTIONAL_POSITIVE,
    "roll_lag_s": OPTIONAL_POSITIVE,
    "wind": Rule("two finite numbers (m/s)", _point), "safety": Rule(
        f"None or one of {', '.join(SAFETY_FILTERS)}", lambda v: v is None or v in SAFETY_FILTERS),
}

