"""Static rows: the speed polygon on v_1..v_N and the acceleration box on u_0..u_{N-1} (5.9-5.10).

Per step k = 1..N, the rows a . v_k <= b of :func:`..constraints.speed_polygon` and
a . u_{k-1} <= b of :func:`..constraints.accel_box` on the predicted state e_k, written in the
decision vector v through the predictions, E = Te e0 + Se v + We W:

    M Se v <= b - M Te e0 - zeta(M We),

with M the rows' selector on the stacked states (6N columns) and zeta the mode's disturbance
tightening (7.28; 0 for the non-robust modes). They never soften. The speed rows the UAV cannot
reach within the acceleration limit are left out (:func:`..screening.reachable_speed_rows`):
the same feasible set, a smaller QP.
"""

from __future__ import annotations

import numpy as np

from ...constraints import accel_box, speed_polygon
from ...model import NX, UPREV, VEL
from ..screening import reachable_speed_rows
from ..step import RowBlock, StepData


class StaticRows:
    """The static rows of a planner, built once per structure.

    Attributes
    ----------
    A_v : (R, 2N) the rows' map of v;  A_e0 : (R, 6) their map of e0.
    b : (R,) their tightened right-hand sides (m/s, m/s^2).
    normals : (R, 2) each row's velocity normal a (0 for the acceleration rows).
    steps : (R,) int, each speed row's step k = 1..N (0 for the acceleration rows, always kept).
    """

    name = "static"

    def __init__(self, planner):
        setup, pred, N = planner.setup, planner.pred, planner.setup.horizon
        self.setup = setup
        sp_a, sp_b = speed_polygon(setup.speed_max)
        ac_a, ac_b = accel_box(setup.accel_max)
        rows, offs = [], []
        for k in range(N):
            for a_blk, b_blk, part in ((sp_a, sp_b, VEL), (ac_a, ac_b, UPREV)):
                M = np.zeros((len(b_blk), N * NX))
                M[:, k * NX + part.start:k * NX + part.stop] = a_blk
                rows.append(M)
                offs.append(b_blk)
        Ms = np.vstack(rows)
        self.A_v, self.A_e0 = Ms @ pred.Se, Ms @ pred.Te
        self.b = np.concatenate(offs) - planner.tightening_rows(Ms @ pred.We)
        per_step = len(sp_b) + len(ac_b)
        speed = np.tile(np.arange(per_step) < len(sp_b), N)
        self.normals = np.tile(np.vstack([sp_a, np.zeros_like(ac_a)]), (N, 1))
        self.steps = np.where(speed, np.repeat(np.arange(1, N + 1), per_step), 0)

    def rows(self, step: StepData) -> RowBlock:
        """The rows the UAV at ``step.x`` can reach, hard."""
        keep = reachable_speed_rows(self.normals, self.steps, self.b, step.x[VEL], self.setup.dt,
                                    self.setup.accel_max)
        return RowBlock(self.A_v[keep], (self.b - self.A_e0 @ step.e0)[keep])
