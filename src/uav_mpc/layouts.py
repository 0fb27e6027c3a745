"""Random, solvable mission layouts that nobody tuned the planners for.

A layout is a full :class:`~uav_mpc.scenario.Scenario`. Each one draws:

- a target and a start 2.5-3.5 km apart (the UAV at 20 m/s towards the target, 60 m/s top speed);
- three defence layers around the target (outer, middle, inner radius as fractions of that
  distance, the proportions of thesis-7.1) with 4-9 platforms between start and target, of which
  2-6 pursue at 10 m/s up to the kind's limit, each of range 150-400 m plus a 0 or 25 m buffer;
- dt 0.2 or 0.5 s, N 8-20, deflection 0 or 30 degrees, process noise 0-2 m/s^2 per axis within
  a 3 m/s^2 bound, GPS noise 0-3 m, and its own noise seed.

Solvable by construction: every pair of ranges (plus buffers) is separated by at least the kind's
corridor, and the start and the target lie at least one corridor outside every range (plus
buffer), so the discs are disjoint and an open path of that width joins start and target.
Kinds: ``moderate`` (corridors >= 250 m, pursuers <= 25 m/s), ``dense`` (corridors >= 120 m,
pursuers <= 35 m/s, platforms packed against each other) and ``mixed`` (each layout one of the
two, drawn); ``field``, a large threat picture: 40-100 platforms (2-6 pursuing at <= 25 m/s)
with corridors >= 150 m within 25 degrees of a 12-16 km track, 600 s to fly it (not drawn by
``mixed``); ``ringed``, the target ringed at every bearing: 4-6 static and 3-6 mobile platforms
(pursuers 10-45 m/s), one per sector of 360/n degrees around it, with corridors >= 120 m (not
drawn by ``mixed``).
:func:`draw_layouts` is deterministic per seed, and layout i does not depend on how many are
drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .assumptions import FLEET_ARRIVAL_WINDOW_S
from .scenario import (
    FleetConfig,
    Scenario,
    UavConfig,
    parse_scenario,
    scenario_dict,
    write_scenario,
)

UAV_SPEED_MAX = 60.0  # m/s (pursuers fly 10-35 m/s against the UAV's 60 m/s)
UAV_START_SPEED = 20.0  # m/s towards the target, as thesis-7.1
UAV_ACCEL_MAX = 20.0  # m/s^2 per axis, as thesis-7.1
START_DISTANCE = (2500.0, 3500.0)  # m, start to target
PLATFORMS = (4, 9)  # inclusive
MAX_TIME = 300.0  # s: about five times the straight flight at full speed
SECTOR_DEG = 75.0  # platforms within this angle of the target-to-start bearing


@dataclass(frozen=True)
class LayoutKind:
    """How crowded a layout is. Distances m, speeds m/s, times s."""

    corridor: float  # least open gap between two ranges+buffers, and around start and target
    pursuer_speed_max: float  # fastest pursuer
    packed: float  # probability that a platform is placed next to one already drawn
    packed_gap: float  # that platform's gap is drawn in [corridor, corridor + packed_gap]
    platforms: tuple[int, int] = PLATFORMS  # inclusive
    start_distance: tuple[float, float] = START_DISTANCE  # start to target
    max_time: float = MAX_TIME
    sector_deg: float = SECTOR_DEG  # half-angle (deg) about the target-to-start bearing
    #: Ringed layouts: (static, mobile) platform counts, each inclusive, and the platforms placed
    #: round the target at every bearing (:func:`_ring_platforms`); None: ``platforms`` in the
    #: sector, PURSUERS of them mobile.
    ring: tuple[tuple[int, int], tuple[int, int]] | None = None


#: The kinds of layout: corridor width (m), pursuer speed limits (m/s), how many platforms over
#: how long a track.
KINDS = {
    "moderate": LayoutKind(corridor=250.0, pursuer_speed_max=25.0, packed=0.3, packed_gap=250.0),
    "dense": LayoutKind(corridor=120.0, pursuer_speed_max=35.0, packed=0.7, packed_gap=120.0),
    "field": LayoutKind(corridor=150.0, pursuer_speed_max=25.0, packed=0.3, packed_gap=200.0,
                        platforms=(40, 100), start_distance=(12000.0, 16000.0), max_time=600.0,
                        sector_deg=25.0),
    "ringed": LayoutKind(corridor=120.0, pursuer_speed_max=45.0, packed=0.0, packed_gap=0.0,
                         ring=((4, 6), (3, 6))),
}
#: The kinds ``mixed`` draws from, one per layout.
MIXED = ("moderate", "dense")
LAYOUT_KINDS = (*KINDS, "mixed")

LAYER_FRACTIONS = ((0.75, 0.9), (0.45, 0.6), (0.15, 0.3))  # layer radius / start distance
RANGES = (150.0, 400.0)  # m
BUFFERS = (0.0, 25.0)  # m
PURSUERS = (2, 6)  # inclusive
PURSUER_SPEED_MIN = 10.0  # m/s
DTS = (0.2, 0.5)  # s
HORIZONS = (8, 20)  # inclusive
DEFLECTIONS_DEG = (0.0, 30.0)
PROCESS_STD_MAX, PROCESS_BOUND, GPS_STD_MAX = 2.0, 3.0, 3.0  # m/s^2, m/s^2, m
PLACEMENT_TRIES = 10_000
#: Ringed layouts: a platform's centre lies this far (fraction of the start distance) beyond the
#: corridor around the target, at most; its bearing within this fraction of its sector's width of
#: the sector's middle.
RING_DEPTH, RING_JITTER = 0.35, 0.35
FLEET_SPACING = 150.0  # m between two UAVs abreast (--fleet N)
FLEET_SEPARATION = 60.0  # m, separation_m of a fleet drawn abreast
FLEET_SETBACK = 100.0  # m: the line moves back this far at a time until every start is clear
FLEET_SETBACK_TRIES = 30


def draw_layout(
    rng: np.random.Generator, kind: str = "moderate", name: str = "layout"
) -> Scenario:
    """One random solvable layout of ``kind`` (:data:`LAYOUT_KINDS`), drawn from ``rng``.

    Raises
    ------
    ValueError
        If ``kind`` is not one of :data:`LAYOUT_KINDS`.
    """
    if kind not in LAYOUT_KINDS:
        raise ValueError(f"kind: expected one of {', '.join(LAYOUT_KINDS)}, got {kind!r}")
    drawn = str(rng.choice(list(MIXED))) if kind == "mixed" else kind
    k = KINDS[drawn]
    target = np.round(rng.uniform(2000.0, 4000.0, 2), 1)
    distance = rng.uniform(*k.start_distance)
    bearing = rng.uniform(-np.pi, np.pi)  # from the target to the start
    start = np.round(target + distance * np.array([np.cos(bearing), np.sin(bearing)]), 1)
    heading = (target - start) / np.linalg.norm(target - start)
    layers = [round(float(rng.uniform(*f)) * distance, 1) for f in LAYER_FRACTIONS]
    if k.ring is None:
        n = int(rng.integers(k.platforms[0], k.platforms[1] + 1))
        pursuers = int(rng.integers(PURSUERS[0], min(PURSUERS[1], n) + 1))
        discs = _place_platforms(rng, k, n, target, start, bearing, distance)
    else:
        (s_lo, s_hi), (m_lo, m_hi) = k.ring
        statics, pursuers = int(rng.integers(s_lo, s_hi + 1)), int(rng.integers(m_lo, m_hi + 1))
        discs = _ring_platforms(rng, k, statics + pursuers, target, start, distance)
    enemies = []
    for j, (position, radius, buffer) in enumerate(discs):
        rho = float(np.linalg.norm(position - target))
        layer = int(rng.integers(1, 1 + sum(r >= rho for r in layers))) if rho <= layers[0] else 1
        speed = (
            round(float(rng.uniform(PURSUER_SPEED_MIN, k.pursuer_speed_max)), 1)
            if j < pursuers
            else 0.0
        )
        enemies.append(
            dict(
                id=f"{'pursuer' if speed else 'static'}-{j}",
                position=position.tolist(),
                range=radius,
                layer=layer,
                speed_max=speed,
                buffer=buffer,
            )
        )
    data = dict(
        name=name,
        source=f"uav_mpc.layouts, kind {drawn}",
        planner=dict(
            mode="minmax",
            horizon=int(rng.integers(HORIZONS[0], HORIZONS[1] + 1)),
            dt=float(rng.choice(DTS)),
            q=1.0,
            r=10.0,
            deflection_deg=float(rng.choice(DEFLECTIONS_DEG)),
            deflection_trigger_deg=22.5,
        ),
        uav=dict(
            position=start.tolist(),
            velocity=np.round(UAV_START_SPEED * heading, 3).tolist(),
            speed_max=UAV_SPEED_MAX,
            accel_max=UAV_ACCEL_MAX,
        ),
        target=dict(position=target.tolist(), radius=25.0),
        defence_layers=layers,
        enemies=enemies,
        noise=dict(
            process_std=round(float(rng.uniform(0.0, PROCESS_STD_MAX)), 2),
            process_bound=PROCESS_BOUND,
            measurement_std=round(float(rng.uniform(0.0, GPS_STD_MAX)), 2),
        ),
        seed=int(rng.integers(0, 2**31)),
        max_time=k.max_time,
    )
    return parse_scenario(data, name)


def _place_platforms(
    rng: np.random.Generator,
    k: LayoutKind,
    n: int,
    target: np.ndarray,
    start: np.ndarray,
    bearing: float,
    distance: float,
) -> list[tuple[np.ndarray, float, float]]:
    """``n`` discs (centre (2,) m, range m, buffer m), a corridor between every two.

    Corridors also keep start and target clear. Rejection sampling; a packed disc is drawn
    next to a placed one.
    """
    discs: list[tuple[np.ndarray, float, float]] = []
    for _ in range(PLACEMENT_TRIES):
        if len(discs) == n:
            return discs
        radius, buffer = round(float(rng.uniform(*RANGES))), float(rng.choice(BUFFERS))
        outer = radius + buffer
        if discs and rng.uniform() < k.packed:
            c, r, b = discs[int(rng.integers(len(discs)))]
            gap = rng.uniform(k.corridor, k.corridor + k.packed_gap)
            a = rng.uniform(-np.pi, np.pi)
            centre = c + (r + b + gap + outer) * np.array([np.cos(a), np.sin(a)])
        else:
            rho = rng.uniform(0.1, 0.85) * distance
            a = bearing + np.radians(rng.uniform(-k.sector_deg, k.sector_deg))
            centre = target + rho * np.array([np.cos(a), np.sin(a)])
        centre = np.round(centre, 1)
        if _fits(centre, outer, discs, (target, start), k.corridor):
            discs.append((centre, float(radius), buffer))
    raise RuntimeError(
        f"could not place {n} platforms with {k.corridor} m corridors in {PLACEMENT_TRIES} tries"
    )


def _fits(
    centre: np.ndarray,
    outer: float,
    discs: list[tuple[np.ndarray, float, float]],
    points: tuple[np.ndarray, ...],
    corridor: float,
) -> bool:
    """Whether a disc at ``centre`` (2,) m of radius ``outer`` m leaves ``corridor`` m open.

    Open to every disc of ``discs`` and around each of ``points`` (start and target).
    """
    clear = min(float(np.linalg.norm(centre - q)) for q in points) - outer
    gaps = [np.linalg.norm(centre - c) - outer - r - b for c, r, b in discs]
    return clear >= corridor and min(gaps, default=np.inf) >= corridor


def _ring_platforms(
    rng: np.random.Generator,
    k: LayoutKind,
    n: int,
    target: np.ndarray,
    start: np.ndarray,
    distance: float,
) -> list[tuple[np.ndarray, float, float]]:
    """``n`` discs (centre (2,) m, range m, buffer m) round ``target``, one per sector of 2 pi / n.

    The sectors start at a random bearing and are visited in a random order (so the mobile
    platforms, the first ones, sit at random bearings); each disc lies within RING_JITTER of its
    sector's middle, its edge one corridor to RING_DEPTH ``distance`` beyond the corridor around
    the target. Rejection sampling with the corridors of :func:`_place_platforms`.
    """
    base = rng.uniform(-np.pi, np.pi)
    for _ in range(PLACEMENT_TRIES // 100):
        discs: list[tuple[np.ndarray, float, float]] = []
        for sector in rng.permutation(n):
            for _ in range(100):
                radius, buffer = round(float(rng.uniform(*RANGES))), float(rng.choice(BUFFERS))
                outer = radius + buffer
                a = base + 2 * np.pi * (sector + rng.uniform(-RING_JITTER, RING_JITTER)) / n
                rho = outer + k.corridor + rng.uniform(0.0, RING_DEPTH) * distance
                centre = np.round(target + rho * np.array([np.cos(a), np.sin(a)]), 1)
                if _fits(centre, outer, discs, (target, start), k.corridor):
                    discs.append((centre, float(radius), buffer))
                    break
            else:
                break
        if len(discs) == n:
            return discs
    raise RuntimeError(
        f"could not ring the target with {n} platforms and {k.corridor} m corridors"
    )


def draw_layouts(count: int, seed: int, kind: str = "moderate") -> list[Scenario]:
    """``count`` layouts named ``<kind>-s<seed>-<i>``; layout i depends only on (seed, kind, i)."""
    if count < 0:
        raise ValueError(f"count: expected an integer >= 0, got {count}")
    children = np.random.SeedSequence(seed).spawn(count)
    return [
        draw_layout(np.random.default_rng(c), kind, f"{kind}-s{seed}-{i:03d}")
        for i, c in enumerate(children)
    ]


def write_layouts(layouts: list[Scenario], folder: str | Path) -> list[Path]:
    """Each layout as ``folder/<name>.yaml``, a scenario file `uav-mpc simulate` flies."""
    return [write_scenario(s, Path(folder) / f"{s.name}.yaml") for s in layouts]


def layout_kind(s: Scenario) -> str:
    """The kind (moderate | dense | field | ringed) a layout was drawn as; "" for others."""
    prefix = "uav_mpc.layouts, kind "
    return s.source[len(prefix) :] if s.source.startswith(prefix) else ""


def abreast(scenario: Scenario, n: int, spacing: float = FLEET_SPACING,
            separation_m: float = FLEET_SEPARATION, arrival: str = "together",
            window_s: float = FLEET_ARRIVAL_WINDOW_S) -> Scenario:
    """``scenario`` flown by ``n`` UAVs abreast (ids uav1..uavN), one shared target.

    The UAVs stand on the line through the scenario's start across the direction to the target,
    ``spacing`` m apart and centred on the start, each with the scenario's UAV velocity and
    limits; the fleet keeps ``separation_m`` and arrives ``arrival`` within ``window_s``. Where
    a start would lie within a corridor (250 m) of a range (+buffer), the whole line moves back
    from the target by FLEET_SETBACK until every start is clear (a layout guarantees that only
    for its own start). The name gets ``-fleet<n>``.

    Raises
    ------
    ValueError
        If n < 1, or no setback within FLEET_SETBACK_TRIES clears every start.
    """
    if n < 1:
        raise ValueError(f"fleet: expected an integer >= 1, got {n}")
    u = scenario.uav
    heading = scenario.target.position - u.position
    heading = heading / np.linalg.norm(heading)
    across = np.array([-heading[1], heading[0]])
    offsets = (np.arange(n) - (n - 1) / 2) * spacing
    clearance = KINDS["moderate"].corridor
    for back in range(FLEET_SETBACK_TRIES):
        starts = np.round(u.position - back * FLEET_SETBACK * heading
                          + offsets[:, None] * across, 1)
        if all(np.linalg.norm(p - e.position) > e.range + e.buffer + clearance
               for p in starts for e in scenario.enemies):
            break
    else:
        raise ValueError(f"{scenario.name}: no line of {n} UAVs {spacing:g} m apart starts clear "
                         "of the ranges")
    uavs = tuple(UavConfig(p, u.velocity.copy(), u.speed_max, u.accel_max, id=f"uav{i + 1}")
                 for i, p in enumerate(starts))
    fleet = replace(scenario, name=f"{scenario.name}-fleet{n}", uav=uavs[0], uavs=uavs,
                    fleet=FleetConfig(separation_m, arrival, window_s))
    return parse_scenario(scenario_dict(fleet), fleet.name)  # checked as a file would be
