"""Mission scenarios: the YAML files of ``scenarios/`` loaded into typed, validated objects.

The format is documented in ``scenarios/README.md``. Loading is strict: an unknown key, a value
of the wrong type or out of range, a duplicate enemy id, a layer index out of range, or a start
or target inside a firing range each produce one line naming the file, the key and what was
expected; all problems of a file are reported together in one :class:`ScenarioError`, and no
input (unreadable, not UTF-8, not YAML, any YAML document) raises anything else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from .assumptions import DEFAULT_PURSUIT_GAIN, FLEET_ARRIVAL_WINDOW_S
from .rules import (
    FLEET_ARRIVALS,
    FLEET_ID,
    MODES,  # noqa: F401  (re-exported: the modes a scenario names)
    NONNEGATIVE,
    PLANNER_KEYS,
    POSITIVE,
    Key,
)


class ScenarioError(ValueError):
    """A scenario file is malformed.

    ``source`` is the file, ``problems`` lists one ``key: expected ..., got ...`` message per bad
    field; the text of the error repeats the file on every line, ``FILE: key: expected ...``.
    """

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = problems
        n = len(problems)
        super().__init__(f"{source}: invalid scenario ({n} problem{'s' * (n != 1)})\n"
                         + "\n".join(f"  {source}: {p}" for p in problems))


def _default(name: str) -> Any:
    return PLANNER_KEYS[name].default


@dataclass(frozen=True)
class PlannerConfig:
    """Planner settings, the ``planner:`` keys of :data:`~uav_mpc.rules.PLANNER_KEYS`.

    ``q``, ``r`` are the weights on position error and input increments; ``dt`` s;
    ``deflection_deg`` degrees; ``disturbance_bound`` m/s^2 per axis (None:
    noise.process_bound); ``time_budget`` s per step (None: assumptions.TIME_BUDGET_FRACTION
    dt); ``estimation_kappa`` standard deviations of estimation-error tightening.
    """

    mode: str
    horizon: int
    dt: float
    q: float
    r: float
    deflection_deg: float = _default("deflection_deg")
    deflection_trigger_deg: float = _default("deflection_trigger_deg")
    disturbance_bound: float | None = _default("disturbance_bound")
    time_budget: float | None = _default("time_budget")
    estimation_kappa: float = _default("estimation_kappa")
    constraints: str = _default("constraints")
    on_infeasible: str = _default("on_infeasible")
    route: str = _default("route")
    terminal: str = _default("terminal")


@dataclass(frozen=True)
class UavConfig:
    """The UAV at t = 0 and its limits; in a fleet also its name and its own target, if any."""

    position: np.ndarray  # (2,) m
    velocity: np.ndarray  # (2,) m/s
    speed_max: float  # m/s
    accel_max: float  # m/s^2 per axis
    # The envelope of a fixed-wing aircraft (planners/rows/envelope.py); 0 / None: no such limit.
    speed_min: float = 0.0  # m/s: the least airspeed (0: the thesis's double integrator)
    accel_normal_max: float | None = None  # m/s^2 normal to the track (the bank limit)
    accel_forward_max: float | None = None  # m/s^2 along the track (full thrust)
    accel_brake_max: float | None = None  # m/s^2 against the track (idle and drag)
    jerk_max: float | None = None  # m/s^3 per axis, the rate limit of the command
    roll_lag_s: float | None = None  # s: how late the aircraft answers a command (its roll lag)
    id: str = "uav"  # in a fleet: the UAV's name, its namespace /<id> and its output folder
    target: Target | None = None  # in a fleet: its own target (None: the scenario's)

    def envelope(self) -> dict:
        """The envelope fields as :class:`~uav_mpc.planners.PlannerSetup` takes them."""
        return {k: getattr(self, k) for k in ENVELOPE_KEYS}


#: The optional envelope keys of the ``uav`` block (UavConfig fields, PlannerSetup fields).
ENVELOPE_KEYS = ("speed_min", "accel_normal_max", "accel_forward_max", "accel_brake_max",
                 "jerk_max", "roll_lag_s")
#: Plant models (``plant.model``): the thesis's unicycle, or a JSBSim aircraft by name.
PLANT_MODELS = ("unicycle", "jsbsim")
#: JSBSim's turbulence levels (``wind.turbulence``).
TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")
#: The aircraft a JSBSim plant flies when ``plant.aircraft`` is not given.
DEFAULT_AIRCRAFT = "J3Cub"


@dataclass(frozen=True)
class PlantConfig:
    """The true aircraft: ``model`` (PLANT_MODELS) and, for jsbsim, the ``aircraft`` by name."""

    model: str = "unicycle"
    aircraft: str = DEFAULT_AIRCRAFT


@dataclass(frozen=True)
class Wind:
    """Steady wind ``speed_mps`` from ``from_deg`` (deg clockwise from north), and turbulence."""

    speed_mps: float = 0.0
    from_deg: float = 0.0
    turbulence: str = "none"  # TURBULENCE_LEVELS

    @property
    def velocity(self) -> np.ndarray:
        """Where the air moves (2,) m/s ENU: wind from the north blows towards -y."""
        a = math.radians(self.from_deg)
        return -self.speed_mps * np.array([math.sin(a), math.cos(a)])


@dataclass(frozen=True)
class Target:
    """The target disc."""

    position: np.ndarray  # (2,) m
    radius: float  # m


@dataclass(frozen=True)
class FleetConfig:
    """How the UAVs of a fleet fly together (docs/fleet.md)."""

    separation_m: float  # least distance between two UAVs (m)
    arrival: str = "together"  # FLEET_ARRIVALS: together (paced to one time) | any
    arrival_window_s: float = FLEET_ARRIVAL_WINDOW_S  # the spread "together" aims within (s)


@dataclass(frozen=True)
class EnemyConfig:
    """One defence platform as the scenario file gives it."""

    id: str
    position: np.ndarray  # (2,) m
    range: float  # effective firing range r_e, m
    layer: int  # 1-based index into defence_layers
    speed_max: float  # 0 = static
    buffer: float = 0.0  # planning margin, r'_e = r_e + buffer
    pursuit_gain: float = DEFAULT_PURSUIT_GAIN  # K_e, 1/s


@dataclass(frozen=True)
class Noise:
    """Process disturbance and measurement noise levels."""

    process_std: float  # m/s^2 per axis
    process_bound: float  # clip bound, 0 = unbounded
    measurement_std: float  # m


@dataclass(frozen=True)
class Scenario:
    """A whole mission: planner settings, UAV, target, defences, noise, seed, time limit (s)."""

    name: str
    source: str
    planner: PlannerConfig
    uav: UavConfig
    target: Target
    defence_layers: tuple[float, ...]
    enemies: tuple[EnemyConfig, ...]
    noise: Noise
    seed: int
    max_time: float
    path: str = field(default="<memory>", compare=False)
    plant: PlantConfig = field(default_factory=PlantConfig)
    wind: Wind = field(default_factory=Wind)
    #: Every UAV, ``uav`` first; a file with ``uav:`` has that one. The order is the priority.
    uavs: tuple[UavConfig, ...] = ()
    fleet: FleetConfig | None = None  # a file with ``uavs:``: how they fly together

    @property
    def members(self) -> tuple[UavConfig, ...]:
        """The UAVs of the mission in priority order: ``uavs``, or the one ``uav``."""
        return self.uavs or (self.uav,)

    @property
    def is_fleet(self) -> bool:
        """Whether the file gave ``uavs:`` (a fleet, even of one) rather than ``uav:``."""
        return self.fleet is not None

    def member(self, i: int) -> "Scenario":
        """The mission of UAV i alone: its UAV, its target, no fleet (what one planner flies)."""
        u = self.members[i]
        return replace(self, uav=u, target=u.target or self.target, uavs=(), fleet=None)

    @property
    def disturbance_bound(self) -> float:
        """Per-axis disturbance bound (m/s^2) the robust planner assumes."""
        b = self.planner.disturbance_bound
        return self.noise.process_bound if b is None else b



# --- validation helpers ------------------------------------------------------------------


def _finite_number(v: Any) -> bool:
    """A YAML int or float (not a bool) representable as a finite float."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer beyond the float range
        return False


_NAN_POINT = np.full(2, np.nan)


class _Checker:
    """Collects one message per bad field: ``key: expected ..., got ...``.

    A value that fails its check is replaced by NaN (or a neutral default), so later checks
    that depend on it (the speed limit, the geometry) stay silent instead of repeating it.
    """

    def __init__(self, source: str):
        self.source = source
        self.problems: list[str] = []

    def fail(self, key: str, expected: str, got: Any) -> None:
        text = repr(got)
        shown = text if len(text) <= 80 else text[:77] + "..."
        self.problems.append(f"{key}: expected {expected}, got {shown}")

    def mapping(self, data: Any, key: str, required: set[str], optional: set[str]) -> dict:
        if not isinstance(data, dict):
            self.fail(key or "<top level>", "a mapping", data)
            return {}
        prefix = key + "." if key else ""
        allowed = ", ".join(sorted(required | optional))
        for k in data:
            if k not in required | optional:
                self.problems.append(f"{prefix}{k}: unknown key (allowed: {allowed})")
        for k in sorted(required - set(data)):
            self.problems.append(f"{prefix}{k}: missing required key")
        return data

    def section(self, parent: dict, key: str, required: set[str], optional: set[str]) -> dict:
        """A nested mapping; a missing one was reported by its parent, so its keys are not."""
        return self.mapping(parent[key], key, required, optional) if key in parent else {}

    def number(self, data: dict, key: str, path: str,
               check: Callable[[float], bool] = lambda v: True,
               expected: str = "a finite number", default: float | None = None) -> float:
        if key not in data:
            return math.nan if default is None else default
        v = data[key]
        if not _finite_number(v) or not check(float(v)):
            self.fail(path, expected, v)
            return math.nan
        return float(v)

    def integer(self, data: dict, key: str, path: str, minimum: int) -> int:
        v = data.get(key, minimum)
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            self.fail(path, f"an integer >= {minimum}", v)
            return minimum
        return v

    def key(self, data: dict, name: str, path: str, key: Key) -> Any:
        """The value of ``name``, read by its ``key`` of :data:`~uav_mpc.rules.PLANNER_KEYS`."""
        if name not in data:
            return key.neutral if key.required else key.default
        v = data[name]
        if key.rule.reason(v) is not None:
            self.fail(path, key.rule.expected, v)
            return key.neutral
        return key.kind(v)

    def string(self, data: dict, key: str, path: str,
               choices: tuple[str, ...] | None = None) -> str:
        if key not in data:
            return ""
        v = data[key]
        if not isinstance(v, str) or not v or (choices and v not in choices):
            self.fail(path, f"one of {', '.join(choices)}" if choices else "a non-empty string", v)
            return ""
        return v

    def point(self, data: dict, key: str, path: str) -> np.ndarray:
        if key not in data:
            return _NAN_POINT.copy()
        v = data[key]
        if not (isinstance(v, list) and len(v) == 2 and all(_finite_number(c) for c in v)):
            self.fail(path, "a list of two finite numbers [x, y] in metres", v)
            return _NAN_POINT.copy()
        return np.array(v, dtype=float)

    def radii(self, data: dict, key: str) -> tuple[float, ...]:
        if key not in data:
            return ()
        v = data[key]
        if not isinstance(v, list) or not v or not all(_finite_number(r) and r > 0 for r in v):
            self.fail(key, "a non-empty list of positive radii in metres, outermost first", v)
            return ()
        if any(a <= b for a, b in zip(v, v[1:])):
            self.fail(key, "strictly decreasing radii (outermost first)", v)
            return ()
        return tuple(float(r) for r in v)


_POSITIVE: dict[str, Any] = dict(check=POSITIVE.holds, expected=POSITIVE.expected)
_NONNEG: dict[str, Any] = dict(check=NONNEGATIVE.holds, expected=NONNEGATIVE.expected)


def parse_scenario(data: Any, source: str = "<memory>") -> Scenario:
    """Validate a decoded YAML document and build a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        Listing every problem found, one per bad field, each naming the key and what was expected.
    """
    c = _Checker(source)
    top = c.mapping(data, "", {"name", "planner", "target", "defence_layers", "enemies",
                               "noise", "max_time"},
                    {"source", "seed", "plant", "wind", "uav", "uavs", "fleet"})
    p = c.section(top, "planner", {k for k, key in PLANNER_KEYS.items() if key.required},
                  {k for k, key in PLANNER_KEYS.items() if not key.required})
    planner = PlannerConfig(**{k: c.key(p, k, f"planner.{k}", key)
                               for k, key in PLANNER_KEYS.items()})
    uavs = _parse_uavs(c, top)
    fleet = None
    if "uavs" in top:  # a missing fleet: section was reported with the uavs
        fleet = _parse_fleet(c, top["fleet"]) if "fleet" in top else FleetConfig(math.nan)
    target = (_parse_target(c, top["target"], "target") if "target" in top
              else Target(_NAN_POINT.copy(), math.nan))
    layers = c.radii(top, "defence_layers")
    enemies = _parse_enemies(c, top.get("enemies", []),
                             len(layers) if "defence_layers" in top else None)
    n = c.section(top, "noise", {"process_std", "process_bound", "measurement_std"}, set())
    noise = Noise(c.number(n, "process_std", "noise.process_std", **_NONNEG),
                  c.number(n, "process_bound", "noise.process_bound", **_NONNEG),
                  c.number(n, "measurement_std", "noise.measurement_std", **_NONNEG))
    if (planner.mode == "minmax" and planner.disturbance_bound is None
            and noise.process_bound == 0 and noise.process_std > 0):
        c.fail("noise.process_bound",
               "a bound > 0 when planner.mode is minmax and the noise is unbounded"
               " (or set planner.disturbance_bound)", 0.0)
    pl = c.section(top, "plant", set(), {"model", "aircraft"})
    plant = PlantConfig(c.string(pl, "model", "plant.model", PLANT_MODELS) or "unicycle",
                        c.string(pl, "aircraft", "plant.aircraft") or DEFAULT_AIRCRAFT)
    w = c.section(top, "wind", set(), {"speed_mps", "from_deg", "turbulence"})
    wind = Wind(c.number(w, "speed_mps", "wind.speed_mps", **_NONNEG, default=0.0),
                c.number(w, "from_deg", "wind.from_deg", default=0.0),
                c.string(w, "turbulence", "wind.turbulence", TURBULENCE_LEVELS) or "none")
    if "source" in top and not isinstance(top["source"], str):
        c.fail("source", "a string", top["source"])
    scenario = Scenario(
        name=c.string(top, "name", "name"), source=str(top.get("source", "")),
        planner=planner, uav=uavs[0], target=target, defence_layers=layers, enemies=enemies,
        noise=noise,
        seed=c.integer(top, "seed", "seed", 0),
        max_time=c.number(top, "max_time", "max_time", **_POSITIVE), path=source,
        plant=plant, wind=wind, uavs=uavs if fleet else (), fleet=fleet)
    _check_geometry(c, scenario)
    if c.problems:
        raise ScenarioError(source, c.problems)
    return scenario


_UAV_KEYS = {"position", "velocity", "speed_max", "accel_max"}


def _parse_target(c: _Checker, data: Any, key: str) -> Target:
    """The target disc ``data`` (reported as ``key``)."""
    t = c.mapping(data, key, {"position", "radius"}, set())
    return Target(c.point(t, "position", f"{key}.position"),
                  c.number(t, "radius", f"{key}.radius", **_POSITIVE))


def _parse_uav(c: _Checker, data: Any, key: str, fleet: bool) -> UavConfig:
    """One UAV at ``key`` (``uav``, or ``uavs[i]`` with its id and optional target)."""
    u = c.mapping(data, key, _UAV_KEYS | ({"id"} if fleet else set()),
                  set(ENVELOPE_KEYS) | ({"target"} if fleet else set()))
    uav = UavConfig(c.point(u, "position", f"{key}.position"),
                    c.point(u, "velocity", f"{key}.velocity"),
                    c.number(u, "speed_max", f"{key}.speed_max", **_POSITIVE),
                    c.number(u, "accel_max", f"{key}.accel_max", **_POSITIVE),
                    c.number(u, "speed_min", f"{key}.speed_min", **_NONNEG, default=0.0))
    envelope: dict[str, Any] = {k: c.number(u, k, f"{key}.{k}", **_POSITIVE) if k in u else None
                                for k in ENVELOPE_KEYS[1:]}
    uav = replace(uav, **envelope)
    if fleet:
        uav = replace(uav, id=c.string(u, "id", f"{key}.id") or "uav",
                      target=(_parse_target(c, u["target"], f"{key}.target") if "target" in u
                              else None))
    if uav.speed_min >= uav.speed_max:  # False when either is NaN (already reported)
        c.fail(f"{key}.speed_min", f"a speed < {key}.speed_max ({uav.speed_max} m/s)",
               uav.speed_min)
    # False when either is NaN (already reported)
    if np.hypot(*uav.velocity) > uav.speed_max + 1e-9:
        c.fail(f"{key}.velocity", f"a speed <= {key}.speed_max ({uav.speed_max} m/s)",
               u.get("velocity"))
    return uav


def _parse_uavs(c: _Checker, top: dict) -> tuple[UavConfig, ...]:
    """``uav:`` (one UAV) or ``uavs:`` (a fleet, unique ids usable as ROS namespaces)."""
    if "uav" in top and "uavs" in top:
        c.problems.append("uavs: expected either uav (one UAV) or uavs (a fleet), not both")
    if "uavs" not in top:
        if "uav" not in top:  # (a top level that is no mapping was reported as such)
            if top:
                c.problems.append("uav: missing required key (or uavs: a fleet)")
            return (UavConfig(_NAN_POINT.copy(), _NAN_POINT.copy(), math.nan, math.nan),)
        if "fleet" in top:
            c.problems.append("fleet: only with uavs (a list of UAVs), not with uav")
        return (_parse_uav(c, top["uav"], "uav", False),)
    raw = top["uavs"]
    if not isinstance(raw, list) or not raw:
        c.fail("uavs", "a non-empty list of UAVs (id, position, velocity, speed_max, accel_max)",
               raw)
        return (UavConfig(_NAN_POINT.copy(), _NAN_POINT.copy(), math.nan, math.nan),)
    if "fleet" not in top:
        c.problems.append("fleet: missing required key with uavs (separation_m, arrival, "
                          "arrival_window_s)")
    out, seen = [], set()
    for i, u in enumerate(raw):
        uav = _parse_uav(c, u, f"uavs[{i}]", True)
        if isinstance(u, dict) and isinstance(u.get("id"), str) and u["id"]:
            if not FLEET_ID.holds(uav.id):
                c.fail(f"uavs[{i}].id", FLEET_ID.expected, uav.id)
            elif uav.id in seen:
                c.problems.append(f"uavs[{i}].id: duplicate id {uav.id!r} (ids must be unique)")
            seen.add(uav.id)
        out.append(uav)
    return tuple(out)


def _parse_fleet(c: _Checker, raw: Any) -> FleetConfig:
    """The ``fleet:`` section (required with ``uavs:``, refused with ``uav:``)."""
    f = c.mapping(raw, "fleet", {"separation_m"},
                  {"arrival", "arrival_window_s"})
    return FleetConfig(
        separation_m=c.number(f, "separation_m", "fleet.separation_m", **_POSITIVE),
        arrival=c.string(f, "arrival", "fleet.arrival", FLEET_ARRIVALS) or "together",
        arrival_window_s=c.number(f, "arrival_window_s", "fleet.arrival_window_s", **_POSITIVE,
                                  default=FLEET_ARRIVAL_WINDOW_S))


def _parse_enemies(c: _Checker, raw: Any, n_layers: int | None) -> tuple[EnemyConfig, ...]:
    """The platforms of the scenario.

    ``n_layers`` is None when defence_layers is missing or 0 when it is invalid, and then layer
    indices are only type-checked (their range cannot be judged).
    """
    if raw is None:
        return ()
    if not isinstance(raw, list):
        c.fail("enemies", "a list of platforms", raw)
        return ()
    out, seen = [], set()
    for i, e in enumerate(raw):
        key = f"enemies[{i}]"
        d = c.mapping(e, key, {"id", "position", "range", "layer", "speed_max"},
                      {"buffer", "pursuit_gain"})
        eid = c.string(d, "id", f"{key}.id")
        if eid in seen:
            c.problems.append(f"{key}.id: duplicate id {eid!r} (ids must be unique)")
        if eid:
            seen.add(eid)
        layer = d.get("layer", 1)
        if isinstance(layer, bool) or not isinstance(layer, int) or layer < 1:
            c.fail(f"{key}.layer", "an integer index into defence_layers, from 1", layer)
            layer = 1
        elif n_layers and layer > n_layers:
            c.fail(f"{key}.layer", f"an integer index into defence_layers, 1..{n_layers}", layer)
            layer = 1
        out.append(EnemyConfig(
            id=eid, position=c.point(d, "position", f"{key}.position"),
            range=c.number(d, "range", f"{key}.range", **_POSITIVE),
            layer=layer,
            speed_max=c.number(d, "speed_max", f"{key}.speed_max", **_NONNEG),
            buffer=c.number(d, "buffer", f"{key}.buffer", **_NONNEG, default=0.0),
            pursuit_gain=c.number(d, "pursuit_gain", f"{key}.pursuit_gain", **_POSITIVE,
                                  default=DEFAULT_PURSUIT_GAIN)))
    return tuple(out)


def _check_geometry(c: _Checker, s: Scenario) -> None:
    """Start and target against the ranges; NaN fields (already reported) compare False."""
    keys = [f"uavs[{j}]" for j in range(len(s.uavs))] if s.is_fleet else ["uav"]
    targets = [("target", s.target)] + [(f"{k}.target", u.target)
                                        for k, u in zip(keys, s.members) if u.target]
    for i, e in enumerate(s.enemies):
        radius = e.range + e.buffer
        for key, u in zip(keys, s.members):
            if np.linalg.norm(u.position - e.position) <= radius:
                c.problems.append(f"{key}.position: starts inside the range (+buffer) of "
                                  f"enemies[{i}] {e.id!r} ({radius:g} m around "
                                  f"{e.position.tolist()})")
        for key, t in targets:
            if e.speed_max == 0 and np.linalg.norm(t.position - e.position) <= radius:
                c.problems.append(f"{key}.position: lies inside the range (+buffer) of static "
                                  f"enemies[{i}] {e.id!r} ({radius:g} m around "
                                  f"{e.position.tolist()}; the mission cannot be completed)")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Raises
    ------
    ScenarioError
        If the file cannot be read or parsed, or any field is invalid.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(str(path), [f"cannot read file: {exc.strerror or exc}"]) from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(str(path),
                            [f"not UTF-8 text: {exc.reason} at byte {exc.start}"]) from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(str(path), [f"not valid YAML: {exc}"]) from exc
    except RecursionError:
        raise ScenarioError(str(path), ["not a scenario: YAML nested too deeply"]) from None
    return parse_scenario(data, str(path))


def with_planner(s: Scenario, **changes) -> Scenario:
    """``s`` with the planner settings ``changes`` (PlannerConfig fields; None values ignored)."""
    changes = {k: v for k, v in changes.items() if v is not None}
    return replace(s, planner=replace(s.planner, **changes)) if changes else s


def scenario_dict(s: Scenario) -> dict:
    """The YAML document of a scenario: ``parse_scenario(scenario_dict(s))`` rebuilds ``s``."""
    planner = {k: v for k, key in PLANNER_KEYS.items() if (v := getattr(s.planner, k)) is not None
               and (key.always_written or v != key.default)}  # None: unset
    extra: dict[str, dict[str, Any]] = {}
    if s.plant != PlantConfig():
        extra["plant"] = dict(model=s.plant.model, aircraft=s.plant.aircraft)
    if s.wind != Wind():
        extra["wind"] = dict(speed_mps=s.wind.speed_mps, from_deg=s.wind.from_deg,
                             turbulence=s.wind.turbulence)
    f = s.fleet
    if f is not None:
        aircraft = dict(uavs=[_uav_dict(u, fleet=True) for u in s.members],
                        fleet=dict(separation_m=f.separation_m, arrival=f.arrival,
                                   arrival_window_s=f.arrival_window_s))
    else:
        aircraft = dict(uav=_uav_dict(s.uav, fleet=False))
    return dict(
        name=s.name, source=s.source, planner=planner, **aircraft,
        target=_target_dict(s.target),
        defence_layers=list(s.defence_layers),
        enemies=[dict(id=e.id, position=e.position.tolist(), range=e.range, layer=e.layer,
                      speed_max=e.speed_max, buffer=e.buffer, pursuit_gain=e.pursuit_gain)
                 for e in s.enemies],
        noise=dict(process_std=s.noise.process_std, process_bound=s.noise.process_bound,
                   measurement_std=s.noise.measurement_std),
        seed=s.seed, max_time=s.max_time, **extra)


def with_plant(s: Scenario, model: str | None = None, aircraft: str | None = None,
               wind: tuple[float, float] | None = None, turbulence: str | None = None) -> Scenario:
    """``s`` with its plant and wind replaced where given (None keeps the file's).

    ``model``: PLANT_MODELS; ``aircraft``: a JSBSim aircraft name; ``wind``: (speed m/s, from
    deg); ``turbulence``: TURBULENCE_LEVELS. Raises ValueError naming a bad value.
    """
    if model is not None and model not in PLANT_MODELS:
        raise ValueError(f"plant: expected one of {', '.join(PLANT_MODELS)}, got {model!r}")
    if turbulence is not None and turbulence not in TURBULENCE_LEVELS:
        raise ValueError(f"turbulence: expected one of {', '.join(TURBULENCE_LEVELS)}, "
                         f"got {turbulence!r}")
    if wind is not None and not (len(wind) == 2 and all(map(_finite_number, wind))
                                 and wind[0] >= 0):
        raise ValueError(f"wind: expected SPEED,FROM_DEG with a finite speed >= 0 (m/s), "
                         f"got {wind!r}")
    plant = replace(s.plant, **{k: v for k, v in (("model", model), ("aircraft", aircraft))
                                if v is not None})
    w = s.wind if wind is None else replace(s.wind, speed_mps=float(wind[0]),
                                            from_deg=float(wind[1]))
    w = w if turbulence is None else replace(w, turbulence=turbulence)
    return replace(s, plant=plant, wind=w)


def _target_dict(t: Target) -> dict:
    return dict(position=t.position.tolist(), radius=t.radius)


def _uav_dict(u: UavConfig, fleet: bool) -> dict:
    """A UAV's mapping: ``uav:`` keys, and in a fleet its id (first) and own target if any."""
    d = dict(position=u.position.tolist(), velocity=u.velocity.tolist(),
             speed_max=u.speed_max, accel_max=u.accel_max)
    d.update({k: v for k, v in u.envelope().items() if v})  # the set limits only
    if not fleet:
        return d
    return dict(id=u.id, **d, **({"target": _target_dict(u.target)} if u.target else {}))


def write_scenario(s: Scenario, path: str | Path) -> Path:
    """Write ``s`` as a scenario YAML file that :func:`load_scenario` reads back unchanged."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(scenario_dict(s), sort_keys=False), encoding="utf-8")
    return path
