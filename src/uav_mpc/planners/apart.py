"""The safety filter's escapes kept apart from the other UAVs of a fleet.

The filter (:mod:`.safety`) picks, among the escapes certified against the platforms, the one
nearest the goal; in a fleet that escape may run into another UAV (the MPC's separation rows,
:mod:`.rows.separation`, are not part of an escape). :func:`escape_apart` scores every escape
against the other UAVs' plans, as the separation rows see them: UAV j at c_j(t) (its plan,
held at its last velocity past the end), within its tube rho_j(t) (:meth:`.rows.separation.
NeighbourPlan.tube`), until it has arrived. An escape is *clear* of j when, over its turn
(sampled as the filter samples it) and its dash up to FLEET_ESCAPE_LOOK_S from now (every
FLEET_ESCAPE_LOOK_DT),

    |e(t) - c_j(t)| >= separation_m + rho_j(t).

Priority (the rows' rule, :mod:`.rows.separation`): the filter takes an escape clear of every
other UAV if one is certified; else one clear of the UAVs ranked before this one (those keep
their own choice, and the later ones, which see this UAV's escape as its plan the next step,
give way); else the one that comes least close to them. Two UAVs therefore never both turn
into each other: of any two, the later one keeps clear of the earlier one's plan.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..assumptions import FLEET_ESCAPE_LOOK_DT, FLEET_ESCAPE_LOOK_S
from .rows.separation import SeparationRows

#: (positions (H, K, 2) m at times (K,) s from the escape's start, dash velocities (H, 2) m/s,
#: optionally the escape's start (s from now, default 0), ``ahead_only``) ->
#: (levels (H,) int: 2 clear of every UAV, 1 of those ranked before, 0 neither;
#: gaps (H,) m, the least distance beyond the discs of the UAVs ranked before, or of all).
#: With ``ahead_only=True`` only the UAVs ranked before are scored: levels 1 (clear of them)
#: or 0, the gaps theirs; what a check that asks for level >= 1 needs, at a fraction of the
#: work (none for the UAV ranked first).
Apart = Callable[..., tuple[np.ndarray, np.ndarray]]


def escape_apart(rows: SeparationRows | None) -> Apart | None:
    """The scorer of the module docstring for the planner of ``rows``; None outside a fleet."""
    if rows is None or rows.separation_m is None:
        return None
    stacks = {ahead_only: rows.plans(ahead_only) for ahead_only in (False, True)}
    if not len(stacks[False]):
        return None
    now, sep = rows.now, rows.separation_m

    def levels(pos: np.ndarray, w: np.ndarray, times: np.ndarray, start: float = 0.0,
               ahead_only: bool = False) -> tuple[np.ndarray, np.ndarray]:
        scored = stacks[ahead_only]
        gaps = np.empty((len(scored), len(pos)))
        if len(scored):
            after = np.arange(times[-1] + FLEET_ESCAPE_LOOK_DT, FLEET_ESCAPE_LOOK_S + 1e-9,
                              FLEET_ESCAPE_LOOK_DT)
            dash = pos[:, -1, None] + (after - times[-1])[None, :, None] * w[:, None]
            points = np.concatenate([pos, dash], axis=1)  # (H, K', 2)
            t = now + start + np.concatenate([times, after])
            away = points[None] - scored.positions(t)[:, None]  # (nJ, H, K', 2)
            d = np.hypot(away[..., 0], away[..., 1])
            gap = np.where(t[None, None] < scored.until[:, None, None],
                           d - sep - scored.tube(t, now)[:, None], np.inf)
            gaps = gap.min(axis=2)
        if ahead_only:
            clear = (gaps >= 0).all(axis=0)
            return clear.astype(int), gaps.min(axis=0, initial=np.inf)
        ahead = scored.ahead
        clear_all = (gaps >= 0).all(axis=0)
        clear_ahead = (gaps[ahead] >= 0).all(axis=0)
        level = np.where(clear_all, 2, np.where(clear_ahead, 1, 0))
        least = np.where(ahead.any(), gaps[ahead].min(axis=0, initial=np.inf), gaps.min(axis=0))
        return level, least

    return levels
