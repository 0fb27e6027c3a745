"""Nominal MPC (5.8-5.16): open-loop predictions, a QP in the input increments dU."""

from ..model import Predictions, open_loop_predictions
from .base import MpcPlanner


class NominalPlanner(MpcPlanner):
    """min_dU  sum_k q|p_k - p_r|^2 + r|du_k|^2 + e_N' P e_N  s.t. (5.16), with P from the DARE."""

    name = "nominal"

    def _predictions(self) -> Predictions:
        return open_loop_predictions(self.model, self.setup.horizon)
