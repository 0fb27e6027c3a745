"""Mission scenarios: the YAML files of ``scenarios/`` loaded into typed, validated objects.

The format is documented in ``scenarios/README.md``. Loading is strict: an unknown key, a value
of the wrong type or out of range, a duplicate enemy id, a layer index out of range, or a start
or target inside a firing range each produce one line naming the file, the key and what was
expected; all problems of a file are reported together in one :class:`ScenarioError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from .assumptions import DEFAULT_PURSUIT_GAIN

MODES = ("nominal", "closed_loop", "minmax")


class ScenarioError(ValueError):
    """A scenario file is malformed; ``problems`` lists one message per bad field."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = problems
        super().__init__(f"{source}: invalid scenario\n" + "\n".join(f"  - {p}" for p in problems))


@dataclass(frozen=True)
class PlannerConfig:
    """Planner settings. ``q``, ``r`` are the weights on position error and input increments."""

    mode: str
    horizon: int
    dt: float
    q: float
    r: float
    deflection_deg: float
    deflection_trigger_deg: float
    disturbance_bound: float | None = None  # m/s^2 per axis; None: noise.process_bound


@dataclass(frozen=True)
class UavConfig:
    position: np.ndarray  # (2,) m
    velocity: np.ndarray  # (2,) m/s
    speed_max: float  # m/s
    accel_max: float  # m/s^2 per axis


@dataclass(frozen=True)
class Target:
    position: np.ndarray  # (2,) m
    radius: float  # m


@dataclass(frozen=True)
class EnemyConfig:
    id: str
    position: np.ndarray  # (2,) m
    range: float  # effective firing range r_e, m
    layer: int  # 1-based index into defence_layers
    speed_max: float  # 0 = static
    buffer: float = 0.0  # planning margin, r'_e = r_e + buffer
    pursuit_gain: float = DEFAULT_PURSUIT_GAIN  # K_e, 1/s


@dataclass(frozen=True)
class Noise:
    process_std: float  # m/s^2 per axis
    process_bound: float  # clip bound, 0 = unbounded
    measurement_std: float  # m


@dataclass(frozen=True)
class Scenario:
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

    @property
    def disturbance_bound(self) -> float:
        """Per-axis disturbance bound (m/s^2) the robust planner assumes."""
        b = self.planner.disturbance_bound
        return self.noise.process_bound if b is None else b

    def with_planner(self, **changes: Any) -> "Scenario":
        """A copy with planner fields replaced (e.g. ``mode``, ``horizon``)."""
        return replace(self, planner=replace(self.planner, **changes))


# --- validation helpers ------------------------------------------------------------------


class _Checker:
    def __init__(self, source: str):
        self.source = source
        self.problems: list[str] = []

    def fail(self, key: str, expected: str, got: Any) -> None:
        self.problems.append(f"{key}: expected {expected}, got {got!r}")

    def mapping(self, data: Any, key: str, required: set[str], optional: set[str]) -> dict:
        if not isinstance(data, dict):
            self.fail(key or "<top level>", "a mapping", data)
            return {}
        for k in data:
            if k not in required | optional:
                allowed = ", ".join(sorted(required | optional))
                self.problems.append(f"{key + '.' if key else ''}{k}: unknown key (allowed: {allowed})")
        for k in sorted(required - set(data)):
            self.problems.append(f"{key + '.' if key else ''}{k}: missing required key")
        return data

    def number(self, data: dict, key: str, path: str, check: Callable[[float], bool] = lambda v: True,
               expected: str = "a finite number", default: float | None = None) -> float:
        if key not in data:
            return math.nan if default is None else default
        v = data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not check(v):
            self.fail(path, expected, v)
            return math.nan
        return float(v)

    def integer(self, data: dict, key: str, path: str, minimum: int) -> int:
        v = data.get(key)
        if key in data and (isinstance(v, bool) or not isinstance(v, int) or v < minimum):
            self.fail(path, f"an integer >= {minimum}", v)
            return minimum
        return v if isinstance(v, int) else minimum

    def string(self, data: dict, key: str, path: str, choices: tuple[str, ...] | None = None) -> str:
        v = data.get(key)
        if key not in data:
            return ""
        if not isinstance(v, str) or not v or (choices and v not in choices):
            self.fail(path, f"one of {', '.join(choices)}" if choices else "a non-empty string", v)
            return choices[0] if choices else ""
        return v

    def point(self, data: dict, key: str, path: str) -> np.ndarray:
        v = data.get(key)
        if key not in data:
            return np.zeros(2)
        ok = (isinstance(v, (list, tuple)) and len(v) == 2
              and all(not isinstance(c, bool) and isinstance(c, (int, float)) and math.isfinite(c) for c in v))
        if not ok:
            self.fail(path, "a list of two finite numbers [x, y] in metres", v)
            return np.zeros(2)
        return np.array(v, dtype=float)


_POSITIVE = dict(check=lambda v: v > 0, expected="a finite number > 0")
_NONNEG = dict(check=lambda v: v >= 0, expected="a finite number >= 0")


def parse_scenario(data: Any, source: str = "<memory>") -> Scenario:
    """Validate a decoded YAML document and build a :class:`Scenario`.

    Raises
    ------
    ScenarioError
        Listing every problem found, each naming the key and what was expected.
    """
    c = _Checker(source)
    top = c.mapping(data, "", {"name", "planner", "uav", "target", "defence_layers", "enemies", "noise", "max_time"},
                    {"source", "seed"})
    p = c.mapping(top.get("planner", {}), "planner",
                  {"mode", "horizon", "dt", "q", "r"},
                  {"deflection_deg", "deflection_trigger_deg", "disturbance_bound"})
    planner = PlannerConfig(
        mode=c.string(p, "mode", "planner.mode", MODES) or "nominal",
        horizon=c.integer(p, "horizon", "planner.horizon", 1),
        dt=c.number(p, "dt", "planner.dt", **_POSITIVE),
        q=c.number(p, "q", "planner.q", **_POSITIVE),
        r=c.number(p, "r", "planner.r", **_POSITIVE),
        deflection_deg=c.number(p, "deflection_deg", "planner.deflection_deg",
                                lambda v: 0 <= v < 90, "degrees in [0, 90)", 0.0),
        deflection_trigger_deg=c.number(p, "deflection_trigger_deg", "planner.deflection_trigger_deg",
                                        lambda v: 0 <= v <= 180, "degrees in [0, 180]", 22.5),
        disturbance_bound=(c.number(p, "disturbance_bound", "planner.disturbance_bound", **_NONNEG)
                           if "disturbance_bound" in p else None),
    )
    u = c.mapping(top.get("uav", {}), "uav", {"position", "velocity", "speed_max", "accel_max"}, set())
    uav = UavConfig(c.point(u, "position", "uav.position"), c.point(u, "velocity", "uav.velocity"),
                    c.number(u, "speed_max", "uav.speed_max", **_POSITIVE),
                    c.number(u, "accel_max", "uav.accel_max", **_POSITIVE))
    if math.isfinite(uav.speed_max) and np.hypot(*uav.velocity) > uav.speed_max + 1e-9:
        c.fail("uav.velocity", f"a speed <= uav.speed_max ({uav.speed_max} m/s)", u.get("velocity"))
    t = c.mapping(top.get("target", {}), "target", {"position", "radius"}, set())
    target = Target(c.point(t, "position", "target.position"), c.number(t, "radius", "target.radius", **_POSITIVE))

    layers_raw = top.get("defence_layers", [])
    layers: tuple[float, ...] = ()
    if (not isinstance(layers_raw, list) or not layers_raw
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0
                   for v in layers_raw)):
        c.fail("defence_layers", "a non-empty list of positive radii in metres, outermost first", layers_raw)
    else:
        layers = tuple(float(v) for v in layers_raw)
        if any(a <= b for a, b in zip(layers, layers[1:])):
            c.fail("defence_layers", "strictly decreasing radii (outermost first)", layers_raw)

    enemies = _parse_enemies(c, top.get("enemies", []), len(layers))
    n = c.mapping(top.get("noise", {}), "noise", {"process_std", "process_bound", "measurement_std"}, set())
    noise = Noise(c.number(n, "process_std", "noise.process_std", **_NONNEG),
                  c.number(n, "process_bound", "noise.process_bound", **_NONNEG),
                  c.number(n, "measurement_std", "noise.measurement_std", **_NONNEG))
    if planner.mode == "minmax" and planner.disturbance_bound is None and noise.process_bound == 0 \
            and noise.process_std > 0:
        c.fail("noise.process_bound", "a bound > 0 when planner.mode is minmax and the noise is unbounded"
               " (or set planner.disturbance_bound)", 0.0)
    name = c.string(top, "name", "name")
    scenario = Scenario(
        name=name, source=str(top.get("source", "")), planner=planner, uav=uav, target=target,
        defence_layers=layers, enemies=enemies, noise=noise,
        seed=c.integer(top, "seed", "seed", 0),
        max_time=c.number(top, "max_time", "max_time", **_POSITIVE), path=source)
    if not c.problems:
        _check_geometry(c, scenario)
    if c.problems:
        raise ScenarioError(source, c.problems)
    return scenario


def _parse_enemies(c: _Checker, raw: Any, n_layers: int) -> tuple[EnemyConfig, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        c.fail("enemies", "a list of platforms", raw)
        return ()
    out, seen = [], set()
    for i, e in enumerate(raw):
        key = f"enemies[{i}]"
        d = c.mapping(e, key, {"id", "position", "range", "layer", "speed_max"}, {"buffer", "pursuit_gain"})
        eid = c.string(d, "id", f"{key}.id")
        if eid in seen:
            c.problems.append(f"{key}.id: duplicate id {eid!r} (ids must be unique)")
        seen.add(eid)
        layer = d.get("layer")
        if "layer" in d and (isinstance(layer, bool) or not isinstance(layer, int) or not 1 <= layer <= max(n_layers, 1)):
            c.fail(f"{key}.layer", f"an integer index into defence_layers, 1..{n_layers}", layer)
            layer = 1
        out.append(EnemyConfig(
            id=eid, position=c.point(d, "position", f"{key}.position"),
            range=c.number(d, "range", f"{key}.range", **_POSITIVE),
            layer=layer if isinstance(layer, int) else 1,
            speed_max=c.number(d, "speed_max", f"{key}.speed_max", **_NONNEG),
            buffer=c.number(d, "buffer", f"{key}.buffer", **_NONNEG, default=0.0),
            pursuit_gain=c.number(d, "pursuit_gain", f"{key}.pursuit_gain", **_POSITIVE,
                                  default=DEFAULT_PURSUIT_GAIN)))
    return tuple(out)


def _check_geometry(c: _Checker, s: Scenario) -> None:
    for i, e in enumerate(s.enemies):
        if np.linalg.norm(s.uav.position - e.position) <= e.range + e.buffer:
            c.problems.append(f"uav.position: starts inside the range (+buffer) of enemies[{i}] {e.id!r}")
        if e.speed_max == 0 and np.linalg.norm(s.target.position - e.position) <= e.range:
            c.problems.append(f"target.position: lies inside the range of static enemies[{i}] {e.id!r}"
                              " (the mission cannot be completed)")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Raises
    ------
    ScenarioError
        If the file cannot be read or parsed, or any field is invalid.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ScenarioError(str(path), [f"cannot read file: {exc.strerror or exc}"]) from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(str(path), [f"not valid YAML: {exc}"]) from exc
    return parse_scenario(data, str(path))
