"""Closed-loop paradigm MPC (6.3-6.10): a QP in the perturbations G on du = -K_cl e + g.

With K_cl and P from the same DARE, the map dU = Tu e0 + Su G is affine and invertible, so this
QP has the same minimiser in dU as the nominal one (the argument of Section 6.4).
"""

from ..model import Predictions, closed_loop_predictions
from .base import MpcPlanner


class ClosedLoopPlanner(MpcPlanner):
    """Closed-loop MPC (6.3-6.10): the decisions G perturb the K_cl feedback du = -K_cl e + g."""

    name = "closed_loop"

    def _predictions(self) -> Predictions:
        return closed_loop_predictions(self.model, self.K, self.setup.horizon)
