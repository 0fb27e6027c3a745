"""Pacing: the speed towards the step's goal capped, so that a fleet arrives together.

The cap (m/s) comes from the fleet's agreed arrival time (:mod:`..pacing`); a row per prediction
step on the velocity, n . v_k <= cap_k, n the unit vector from the estimate to the step's goal,
cap_k = max(cap, n . v_0 - accel_max k dt): a UAV faster than the cap brakes into it at its
limit, so the rows never make a problem infeasible by themselves. Robust planners tighten them
by the disturbance as their own rows.
"""

from __future__ import annotations

import numpy as np

from ...model import NU, NX, POS, VEL
from ..step import RowBlock, StepData


class PaceRows:
    """The pacing rows of one planner: hard, none while :attr:`cap` is None (outside a fleet).

    A row builder of :data:`..pipeline.ROW_BUILDERS`; a fleet sets :attr:`cap` (m/s) before
    each step.
    """

    name = "pace"

    def __init__(self, planner):
        self.planner = planner
        self.cap: float | None = None
        N = planner.setup.horizon
        pr = planner.pred
        self._Se = pr.Se.reshape(N, NX, -1)[:, VEL]  # (N, 2, 2N): v_1..v_N in the decision vector
        self._Te = pr.Te.reshape(N, NX, -1)[:, VEL]
        self._We = pr.We.reshape(N, NX, -1)[:, VEL]

    def rows(self, step: StepData) -> RowBlock:
        """Rows A v <= b (N, 2N): the velocity towards the step's goal at most the cap_k."""
        p = self.planner
        s, N = p.setup, p.setup.horizon
        x = step.x
        heading = p.x_ref[:2] - x[POS]
        dist = float(np.hypot(*heading))
        if self.cap is None or dist < 1e-6:
            return RowBlock(np.zeros((0, NU * N)), np.zeros(0))
        n = heading / dist
        cap = np.maximum(self.cap, float(n @ x[VEL]) - s.accel_max * s.dt * np.arange(1, N + 1))
        A = np.einsum("d,kdv->kv", n, self._Se)
        b = cap - np.einsum("d,kdv,v->k", n, self._Te, step.e0) - float(n @ p.x_ref[VEL])
        if p.tightens:
            b = b - p.tightening_rows(np.einsum("d,kdw->kw", n, self._We))
        return RowBlock(A, b)
