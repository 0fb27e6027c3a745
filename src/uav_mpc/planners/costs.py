"""The cost of a plan as a stacked output z, J = |z|^2 (5.7, 6.8, with the terminal cost).

With the predictions E = Te e0 + Se v + We W of the error e_1..e_N (:class:`..model.Predictions`)
and the inputs' increments dU = Tu e0 + Su v + Wu W,

    J = sum_k q |p_k - p_r|^2 + r |du_k|^2 + e_N' P e_N = |Z0 e0 + Zv v + Zw W|^2,

    z = [sqrt(q) p_1..p_N ; sqrt(r) du_0..du_{N-1} ; L' e_N],   P = L L' (Cholesky),

so each of Z0, Zv, Zw stacks (2N + 2N + 6) rows over its own columns (e0: 6, v: 2N, W: 2N).
"""

from __future__ import annotations

import numpy as np

from ..model import NX, Predictions


def cost_stacks(pred: Predictions, P: np.ndarray, q: float, r: float, horizon: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Z0 (4N+6, 6), Zv (4N+6, 2N), Zw (4N+6, 2N) of the module docstring.

    Parameters
    ----------
    pred : the mode's predictions over ``horizon`` steps.
    P : (6, 6) the terminal weight (the DARE solution, :func:`..model.riccati`).
    q, r : the position and input-increment weights (5.7).
    horizon : N.
    """
    L = np.linalg.cholesky(P)
    last = slice((horizon - 1) * NX, horizon * NX)

    def stack(M_e: np.ndarray, M_u: np.ndarray) -> np.ndarray:
        pos = pred.position_rows(M_e).reshape(2 * horizon, -1)
        return np.vstack([np.sqrt(q) * pos, np.sqrt(r) * M_u, L.T @ M_e[last]])

    return stack(pred.Te, pred.Tu), stack(pred.Se, pred.Su), stack(pred.We, pred.Wu)
