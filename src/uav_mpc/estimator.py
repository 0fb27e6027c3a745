"""Kalman filter on the extended state from position measurements (Appendix A, corrected).

The thesis's update (A.3-A.4) lacks the inverse, a transpose and the prior; the standard form,
as filterpy implements it, is

    x- = A x+ + B du                                   (A.1)
    S- = A S+ A' + Qw                                  (A.2)
    K  = S- C' (C S- C' + Rv)^-1                       (A.3, corrected)
    x+ = x- + K (y - C x-)                             (A.4, corrected)
    S+ = (I - K C) S-                                  (A.5)

with Qw = G G' sigma_w^2 for the acceleration disturbance (G = [B; 0]) and Rv = sigma_v^2 I.
Zero noise in a scenario is replaced by the floors in :mod:`uav_mpc.assumptions`. The previous
input (last two states) is known exactly: its initial variance is zero and no noise enters it.
"""

from __future__ import annotations

import logging
import math

import numpy as np
from filterpy.kalman import KalmanFilter

from .assumptions import INITIAL_COV, MEASUREMENT_VAR_FLOOR, PROCESS_VAR_FLOOR
from .model import NU, NX, ExtendedModel, extended_model

log = logging.getLogger(__name__)


class StateEstimator:
    """Kalman estimator of x = [x, y, vx, vy, ux_prev, uy_prev].

    Parameters
    ----------
    dt : float
        Sample time (s).
    x0 : ndarray (6,)
        Prior mean (the scenario's initial state, zero previous input).
    process_std, measurement_std : float
        sigma_w (m/s^2 per axis) and sigma_v (m), floored.
    """

    def __init__(self, dt: float, x0: np.ndarray, process_std: float, measurement_std: float):
        m: ExtendedModel = extended_model(dt, 1.0)
        kf = KalmanFilter(dim_x=NX, dim_z=2, dim_u=NU)
        kf.F, kf.B, kf.H = m.A, m.B, m.C
        kf.Q = m.D @ m.D.T * max(process_std**2, PROCESS_VAR_FLOOR)
        kf.R = np.eye(2) * max(measurement_std**2, MEASUREMENT_VAR_FLOOR)
        kf.x = np.asarray(x0, float).reshape(NX, 1).copy()
        pos, vel, upr = INITIAL_COV
        kf.P = np.diag([pos, pos, vel, vel, upr, upr]).astype(float)
        self.kf = kf
        self.last_stamp = -math.inf
        self.skipped = 0

    @property
    def x(self) -> np.ndarray:
        """Current estimate (6,)."""
        return self.kf.x.ravel().copy()

    @property
    def P(self) -> np.ndarray:
        """Current covariance (6, 6)."""
        return self.kf.P.copy()

    def predict(self, du: np.ndarray) -> None:
        """Propagate one sample with the applied input increment du (2,) m/s^2 (A.1-A.2)."""
        self.kf.predict(u=np.asarray(du, float).reshape(NU, 1))

    def update(self, y: np.ndarray, stamp: float = math.nan) -> bool:
        """Fuse a position measurement y (2,) m taken at ``stamp`` (s) (A.3-A.5).

        A measurement with NaN/inf entries, or stamped before the last fused one, is skipped with
        a warning (the estimate stays the prediction). Returns whether it was fused.
        """
        y = np.asarray(y, float)
        if y.shape != (2,) or not np.all(np.isfinite(y)):
            self.skipped += 1
            log.warning("skipping non-finite position measurement %s (predict only)", y)
            return False
        if not math.isnan(stamp):
            if stamp < self.last_stamp:
                self.skipped += 1
                log.warning("skipping out-of-order measurement stamped %.3f s < %.3f s",
                            stamp, self.last_stamp)
                return False
            self.last_stamp = stamp
        self.kf.update(y.reshape(2, 1))
        return True


def two_fix_state(ya: np.ndarray, yb: np.ndarray, ua: np.ndarray, dt: float) -> np.ndarray:
    """The extended state (6,) at t_b from consecutive fixes y_a, y_b (2,) m, dt s apart.

    ``ua`` (2,) m/s^2 is the command applied from t_a. Position y_b, velocity
    (y_b - y_a) / dt + u_a dt / 2 (exact for the double integrator without disturbance and
    noise), previous input u_a.
    """
    return np.concatenate([yb, (yb - ya) / dt + ua * dt / 2, ua])


def two_fix_start(fixes: dict[int, np.ndarray], applied: dict[int, np.ndarray],
                  dt: float) -> tuple[int, int, np.ndarray] | None:
    """A filter start from the oldest two consecutive finite fixes: (k_a, k_b, x at t_b), or None.

    ``fixes`` and ``applied`` (commands applied from each step) are keyed by sample step k.
    None: no two consecutive finite fixes yet, or the command applied between the oldest pair
    is not known yet (wait for it rather than start from a later pair).
    """
    steps = sorted(k for k, y in fixes.items() if np.all(np.isfinite(y)))
    for ka, kb in zip(steps, steps[1:]):
        if kb == ka + 1:
            if ka not in applied:
                return None
            return ka, kb, two_fix_state(fixes[ka], fixes[kb], applied[ka], dt)
    return None


