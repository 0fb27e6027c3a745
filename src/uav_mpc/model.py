"""Vehicle model and stacked prediction matrices.

The unicycle (4.1) at constant altitude is exactly linearised by dynamic extension (4.2-4.3)
into a planar double integrator whose input is the Cartesian acceleration u = z'' (4.4).
Discretised exactly with a zero-order hold over ``dt`` (4.5, corrected: B = [dt^2/2; dt]) and
extended with the previous input (5.1-5.2), the planner's state is

    x = [x, y, vx, vy, ux_prev, uy_prev]        (6,)   m, m/s, m/s^2

driven by input increments du = u_k - u_{k-1} (2,) m/s^2 and, for the robust planner, by a
disturbance acceleration added to the applied input, w = diag(bound) W with |W| <= 1 (7.2).

All predictions are written in error coordinates e = x - x_r, where x_r = [target, 0, 0, 0, 0]
is the target at rest; it is an equilibrium of A_bar, so e obeys the same dynamics as x (6.1-6.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .assumptions import DARE_STATE_REGULARISATION

NX = 6  # extended state size
NU = 2  # input (increment) size
POS = slice(0, 2)
VEL = slice(2, 4)
UPREV = slice(4, 6)


@dataclass(frozen=True)
class ExtendedModel:
    """Discrete extended double integrator (5.2) with disturbance input (7.2).

    Attributes
    ----------
    dt : float
        Sample time (s).
    A : ndarray (6, 6)
        A_bar = [[A, B], [0, I]].
    B : ndarray (6, 2)
        B_bar = [B; I], the response to an input increment.
    D : ndarray (6, 2)
        [B; 0] diag(bound): the response to a unit-box disturbance acceleration.
    C : ndarray (2, 6)
        Position measurement C_bar (5.3).
    """

    dt: float
    A: np.ndarray
    B: np.ndarray
    D: np.ndarray
    C: np.ndarray

    def propagate(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The state (6,) one step after x (6,) under the command u (2,) m/s^2, no disturbance.

        (A.1): x+ = A_bar x + B_bar du with the increment du = u - u_prev (u_prev = x[4:6]).
        """
        return self.A @ x + self.B @ (u - x[UPREV])


def double_integrator(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretisation of (4.4): returns A (4, 4) and B (4, 2) = [dt^2/2 I; dt I]."""
    i2 = np.eye(2)
    A = np.block([[i2, dt * i2], [np.zeros((2, 2)), i2]])
    B = np.vstack([0.5 * dt**2 * i2, dt * i2])
    return A, B


def extended_model(dt: float, disturbance_bound: float = 0.0) -> ExtendedModel:
    """The extended model (5.1-5.3), disturbance matrix D (7.2) for a per-axis bound (m/s^2)."""
    A, B = double_integrator(dt)
    Abar = np.block([[A, B], [np.zeros((2, 4)), np.eye(2)]])
    Bbar = np.vstack([B, np.eye(2)])
    D = np.vstack([B, np.zeros((2, 2))]) * disturbance_bound
    C = np.hstack([np.eye(2), np.zeros((2, 4))])
    return ExtendedModel(dt, Abar, Bbar, D, C)


def stage_state_weight(model: ExtendedModel, q: float) -> np.ndarray:
    """C^T Q C (6, 6): the position-error weight of (4.7) on the extended state."""
    return q * model.C.T @ model.C


def riccati(model: ExtendedModel, q: float, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Stabilising gain K_cl (2, 6) and terminal weight P (6, 6) from the DARE (6.3, 8.1).

    Solves P = A'PA - A'PB (R + B'PB)^-1 B'PA + C'QC for (A_bar, B_bar) with R = r I; the
    position-only state weight is regularised by ``DARE_STATE_REGULARISATION`` I.
    """
    Qs = stage_state_weight(model, q) + DARE_STATE_REGULARISATION * np.eye(NX)
    R = r * np.eye(NU)
    P = scipy.linalg.solve_discrete_are(model.A, model.B, Qs, R)
    K = np.linalg.solve(R + model.B.T @ P @ model.B, model.B.T @ P @ model.A)
    return K, P


def lift(A: np.ndarray, B: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray]:
    """Stacked free and forced responses of x_{k+1} = A x_k + B v_k over N steps (5.4, 6.6, 7.4).

    Returns
    -------
    T : ndarray (N n, n)
        [A; A^2; ...; A^N].
    S : ndarray (N n, N m)
        Block lower-triangular, block (i, j) = A^(i-j) B for j <= i.
    """
    n, m = B.shape
    T = np.zeros((N * n, n))
    S = np.zeros((N * n, N * m))
    Ak = np.eye(n)
    blocks = []  # A^k B
    for k in range(N):
        blocks.append(Ak @ B)
        Ak = A @ Ak
        T[k * n:(k + 1) * n] = Ak
    for i in range(N):
        for j in range(i + 1):
            S[i * n:(i + 1) * n, j * m:(j + 1) * m] = blocks[i - j]
    return T, S


@dataclass(frozen=True)
class Predictions:
    """Affine predictions over N steps in a decision vector v (2N,) and disturbance W (2N,).

    E  = Te e0 + Se v + We W     stacked errors e_1..e_N        (6N,)
    dU = Tu e0 + Su v + Wu W     stacked increments du_0..du_{N-1} (2N,)

    For ``nominal`` v = dU (5.4-5.5); for ``closed_loop`` v = G, the perturbations on
    du = -K_cl e + g (6.6-6.7). ``We``, ``Wu`` are the disturbance responses (7.3-7.4), under
    the feedback K_cl when ``feedback`` is true (closed-loop propagation) or open loop otherwise.
    """

    N: int
    Te: np.ndarray
    Se: np.ndarray
    We: np.ndarray
    Tu: np.ndarray
    Su: np.ndarray
    Wu: np.ndarray

    def position_rows(self, M: np.ndarray) -> np.ndarray:
        """Reshape the position rows of a stacked (6N, k) matrix to (N, 2, k)."""
        return M.reshape(self.N, NX, -1)[:, POS, :]


def open_loop_predictions(model: ExtendedModel, N: int) -> Predictions:
    """Open-loop predictions in dU (5.4) with the open-loop disturbance response Omega (7.4)."""
    Te, Se = lift(model.A, model.B, N)
    _, We = lift(model.A, model.D, N)
    zeros_u = np.zeros((N * NU, NX))
    return Predictions(N, Te, Se, We, zeros_u, np.eye(N * NU), np.zeros((N * NU, N * NU)))


def closed_loop_predictions(
    model: ExtendedModel, K: np.ndarray, N: int, feedback: bool = True
) -> Predictions:
    """Predictions in the perturbations G on du = -K e + g (6.5-6.7).

    Phi = A_bar - B_bar K. With ``feedback`` the disturbance is propagated through Phi and the
    feedback's reaction -K e to it appears in dU; without, the disturbance is propagated open
    loop through A_bar as in the thesis (7.3-7.4) and dU does not react to it.
    """
    Phi = model.A - model.B @ K
    Te, Se = lift(Phi, model.B, N)
    # du_k = -K e_k + g_k with e_0 given and e_k (k >= 1) from the rows above (6.7).
    Kblk = np.kron(np.eye(N), K)
    shift = np.vstack(
        [np.zeros((NX, N * NX)), np.eye(N * NX)[:-NX]]
    )  # [e_0..e_{N-1}] from [e_1..e_N]
    e0_rows = np.vstack([np.eye(NX), np.zeros(((N - 1) * NX, NX))])
    Tu = -Kblk @ (e0_rows + shift @ Te)
    Su = np.eye(N * NU) - Kblk @ shift @ Se
    if feedback:
        _, We = lift(Phi, model.D, N)
        Wu = -Kblk @ shift @ We
    else:
        _, We = lift(model.A, model.D, N)
        Wu = np.zeros((N * NU, N * NU))
    return Predictions(N, Te, Se, We, Tu, Su, Wu)
