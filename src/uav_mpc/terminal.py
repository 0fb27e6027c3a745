"""The terminal set of chapter 8: a robustly positively invariant ellipsoid under K_cl.

In error coordinates e = x - x_r about the target at rest (6,), the stabilising feedback
du = -K_cl e (6.3) closes the loop of the extended model (5.2, 7.2):

    e+ = Phi e + D w,   Phi = A_bar - B_bar K_cl,   D = [B; 0],   abs(w_i) <= w_bound_i   (8.1)

with w the acceleration disturbance (m/s^2 per axis). The terminal set of Theorems 5-6 is the
ellipsoid E_P = {e : e' Pi e <= 1} (8.3), built here as the largest-volume ellipsoid that is

* robustly positively invariant: Phi e + D w in E_P for every e in E_P and w in the box;
* inside the input constraints H e <= h (the acceleration box on the previous input and on
  the input the feedback commands, K_cl e in U), the speed polygon, and the range rows around
  the target (one tangent half-plane per platform, at the disc's point nearest the centre).

With Q = Pi^-1 and the S-procedure per vertex w_v of the box, the invariance reads, for a
multiplier lambda in (0, 1) shared by the vertices (Boyd et al., LMIs in System and Control
Theory, 1994, sec. 5.2):

    [[1 - lambda, 0,          (D w_v)'],
     [0,          lambda Q,   Q Phi'  ],   >= 0   for every vertex w_v,
     [D w_v,      Phi Q,      Q       ]]

and a row h' e <= b holds on E_P iff h' Q h <= b^2. For fixed lambda this is a semidefinite
programme in Q (maximise log det Q: cvxpy + Clarabel); lambda is searched on a grid in
(rho(Phi)^2, 1) and refined by golden section. The solver's answer is not trusted: it is built
with a small margin and then certified by :mod:`uav_mpc.terminal_check`, which computes the
exact worst successor by another method.
"""

from __future__ import annotations

import functools
import itertools
import math
import warnings
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from .assumptions import (
    TERMINAL_LAMBDA_GRID,
    TERMINAL_LAMBDA_REFINE,
    TERMINAL_SDP_MARGIN,
    TERMINAL_W_BISECTIONS,
)
from .constraints import accel_box, speed_polygon
from .model import NX, POS, UPREV, VEL, ExtendedModel, extended_model, riccati
from .terminal_check import Certificate, certify, rpi_scale_min
from .terminal_target import terminal_centre


@dataclass(frozen=True)
class ErrorDynamics:
    """e+ = Phi e + D w with abs(w_i) <= w_bound_i (8.1).

    Attributes
    ----------
    Phi : ndarray (6, 6)
        A_bar - B_bar K_cl, the closed loop of the stabilising feedback du = -K_cl e.
    D : ndarray (6, 2)
        [B; 0]: how an acceleration disturbance (m/s^2) enters.
    w_bound : ndarray (2,)
        The box W, per axis (m/s^2).
    K : ndarray (2, 6)
        K_cl (the feedback is du = -K e).
    """

    Phi: np.ndarray
    D: np.ndarray
    w_bound: np.ndarray
    K: np.ndarray

    def vertices(self, scale: float = 1.0) -> np.ndarray:
        """The box's vertices (2^m, m), scaled by ``scale``; the origin alone for an empty box."""
        w = scale * self.w_bound
        if not np.any(w > 0):
            return np.zeros((1, len(w)))
        return np.array(list(itertools.product(*[(-b, b) for b in w])))


def error_dynamics(model: ExtendedModel, K: np.ndarray, w_bound: float) -> ErrorDynamics:
    """The error dynamics of ``model`` under du = -K e, for a per-axis bound (m/s^2)."""
    D = model.D / w_bound if w_bound > 0 else extended_model(model.dt, 1.0).D
    return ErrorDynamics(model.A - model.B @ K, D, np.full(D.shape[1], float(w_bound)), K)


@dataclass(frozen=True)
class Rows:
    """Linear rows H e <= h on the error (6,), each with a name for the certificate."""

    H: np.ndarray
    h: np.ndarray
    names: tuple[str, ...] = ()

    def __add__(self, other: "Rows") -> "Rows":
        return Rows(np.vstack([self.H, other.H]), np.concatenate([self.h, other.h]),
                    self.names + other.names)


def input_rows(dyn: ErrorDynamics, accel_max: float) -> Rows:
    """The acceleration box (6.10) on E_P: (8, 6) rows.

    On the previous input e[4:6] and on the input the feedback commands,
    u = u_prev - K_cl e = (Phi e)[4:6] (K_cl e in U, Theorem 5).
    """
    a, b = accel_box(accel_max)
    on_prev = np.zeros((len(b), NX))
    on_prev[:, UPREV] = a
    on_next = a @ dyn.Phi[UPREV]
    names = tuple(f"u_prev {n}" for n in ("+x", "-x", "+y", "-y")) + tuple(
        f"u_feedback {n}" for n in ("+x", "-x", "+y", "-y"))
    return Rows(np.vstack([on_prev, on_next]), np.concatenate([b, b]), names)


def speed_rows(speed_max: float) -> Rows:
    """The speed polygon (5.9) on the velocity e[2:4] (the target is at rest): (16, 6)."""
    a, b = speed_polygon(speed_max)
    H = np.zeros((len(b), NX))
    H[:, VEL] = a
    return Rows(H, b, tuple(f"speed {i}" for i in range(len(b))))


def range_rows(centre: np.ndarray, centres: np.ndarray, radii: np.ndarray,
               ids: tuple[str, ...] = ()) -> Rows:
    """One half-plane per platform about ``centre`` (2,) m: (nE, 6) rows.

    The tangent (5.12-5.14) at the disc's point nearest the centre,
    -n . e_pos <= dist(centre, c_j) - r_j with n the unit vector from the platform to the centre.
    A platform on the centre gets the +x normal.
    """
    centres = np.asarray(centres, float).reshape(-1, 2)
    d = np.asarray(centre, float) - centres
    dist = np.hypot(d[:, 0], d[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where((dist > 0)[:, None], d / dist[:, None], np.array([1.0, 0.0]))
    H = np.zeros((len(centres), NX))
    H[:, POS] = -n
    names = tuple(f"range {i}" for i in (ids or range(len(centres))))
    return Rows(H, dist - np.asarray(radii, float), names)


@dataclass(frozen=True)
class Ellipsoid:
    """{e : e' Pi e <= 1} and the S-procedure multiplier that certified it in the SDP."""

    Pi: np.ndarray
    lam: float

    @property
    def Q(self) -> np.ndarray:
        """Pi^-1 (6, 6): its shape matrix."""
        return np.linalg.inv(self.Pi)


def _scaling(rows: Rows) -> np.ndarray:
    """A diagonal change of variables (6,) bringing each coordinate to about its row bounds."""
    s = np.ones(NX)
    for i in range(NX):
        hits = np.abs(rows.H[:, i]) > 1e-9
        bounds = rows.h[hits] / np.abs(rows.H[hits, i])
        bounds = bounds[bounds > 0]
        if bounds.size:
            s[i] = float(bounds.min())
    return s


class _Programme:
    """The SDP in Q for a fixed lambda, scaled (e = S e~), built once per (dynamics, rows)."""

    def __init__(self, dyn: ErrorDynamics, rows: Rows, w_scale: float):
        S = np.diag(_scaling(rows))
        self.S = S
        Si = np.linalg.inv(S)
        Phi, D = Si @ dyn.Phi @ S, Si @ dyn.D
        self.Q = cp.Variable((NX, NX), symmetric=True)
        self.lam = cp.Parameter(nonneg=True)
        self.one_minus = cp.Parameter()
        cons = []
        for w in dyn.vertices(w_scale):
            d = (D @ w).reshape(-1, 1)
            cons.append(cp.bmat([
                [cp.reshape(self.one_minus, (1, 1), order="F"), np.zeros((1, NX)), d.T],
                [np.zeros((NX, 1)), self.lam * self.Q, self.Q @ Phi.T],
                [d, Phi @ self.Q, self.Q]]) >> 0)
        H = rows.H @ S
        b = rows.h * (1.0 - TERMINAL_SDP_MARGIN)
        for hi, bi in zip(H, b):
            cons.append(hi @ self.Q @ hi <= bi**2)
        self.problem = cp.Problem(cp.Maximize(cp.log_det(self.Q)), cons)

    def solve(self, lam: float) -> tuple[float, np.ndarray | None]:
        """(log det Q, Pi) of the largest ellipsoid for this lambda, or (-inf, None)."""
        self.lam.value = lam
        self.one_minus.value = 1.0 - lam - TERMINAL_SDP_MARGIN
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.problem.solve(solver=cp.CLARABEL)
        except cp.SolverError:
            return -math.inf, None
        if self.problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self.Q.value is None:
            return -math.inf, None
        Q = self.S @ self.Q.value @ self.S
        Q = 0.5 * (Q + Q.T)
        if np.min(np.linalg.eigvalsh(Q)) <= 0:
            return -math.inf, None
        return float(np.linalg.slogdet(Q)[1]), np.linalg.inv(Q)


def largest_invariant_ellipsoid(dyn: ErrorDynamics, rows: Rows, w_scale: float = 1.0
                                ) -> Ellipsoid | None:
    """The largest-volume robustly invariant ellipsoid inside ``rows``, certified; else None.

    Parameters
    ----------
    dyn : the error dynamics (8.1); the box is ``w_scale`` times its ``w_bound``.
    rows : H e <= h that must hold on the whole ellipsoid (every b must be > 0).

    Returns
    -------
    The ellipsoid with the largest log det Q over the multiplier grid and its golden-section
    refinement whose exact certificate (:func:`.terminal_check.certify`) holds, or None when no
    multiplier gives one (no robustly invariant ellipsoid fits those rows with that box).
    """
    if rows.h.size and np.min(rows.h) <= 0:
        return None
    prog = _Programme(dyn, rows, w_scale)
    rho = float(np.max(np.abs(np.linalg.eigvals(dyn.Phi))))
    lo = rho**2
    # The grid is uniform in log(1 - lambda) between rho^2 and 1 (the best lambda lies near 1
    # for small boxes, near rho^2 for large ones).
    grid = 1.0 - (1.0 - lo) * np.geomspace(1.0, 1e-3, TERMINAL_LAMBDA_GRID + 1)[1:]
    best: tuple[float, float, np.ndarray] | None = None

    def trial(lam: float) -> float:
        nonlocal best
        value, Pi = prog.solve(lam)
        if Pi is None or not certify(Pi, dyn, rows, w_scale).holds:
            return -math.inf
        if best is None or value > best[0]:
            best = (value, lam, Pi)
        return value

    values = [trial(float(lam)) for lam in grid]
    if best is None:
        return None
    i = int(np.argmax(values))
    a, b = float(grid[max(i - 1, 0)]), float(grid[min(i + 1, len(grid) - 1)])
    ratio = (math.sqrt(5) - 1) / 2
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = trial(c), trial(d)
    for _ in range(TERMINAL_LAMBDA_REFINE):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = trial(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = trial(d)
    return Ellipsoid(best[2], best[1])


def largest_disturbance_scale(dyn: ErrorDynamics, rows: Rows) -> tuple[float, Ellipsoid | None]:
    """The largest s in [0, 1] for which an ellipsoid exists with the box s W, by bisection.

    Returns (s, its ellipsoid); (0, None) when none exists even without disturbance.
    """
    found = largest_invariant_ellipsoid(dyn, rows, 0.0)
    if found is None:
        return 0.0, None
    lo, hi = 0.0, 1.0
    for _ in range(TERMINAL_W_BISECTIONS):
        mid = 0.5 * (lo + hi)
        e = largest_invariant_ellipsoid(dyn, rows, mid)
        if e is None:
            hi = mid
        else:
            lo, found = mid, e
    return lo, found


@dataclass(frozen=True)
class TerminalSet:
    """A certified terminal set E_P around ``target`` and everything needed to check it.

    Attributes
    ----------
    dyn : the error dynamics.
    Pi : (6, 6), or None when no set exists with the box W (see ``w_scale_max``).
    inputs, speeds, ranges : the rows that hold on the set.
    target : (2,) m, the set's centre (the scenario's target, or where it was moved).
    real_target : (2,) m, the scenario's target.
    w_scale_max : 1 when a set exists with W; otherwise the largest scale of W for which one
        does (its set is ``Pi_reduced``).
    certificate : the exact check of ``Pi`` (:mod:`.terminal_check`).
    lam : the S-procedure multiplier of the SDP that built it.
    s_min : every scale of the set in [s_min, 1] is robustly invariant.
    """

    dyn: ErrorDynamics
    Pi: np.ndarray | None
    inputs: Rows
    speeds: Rows
    ranges: Rows
    target: np.ndarray
    real_target: np.ndarray
    w_scale_max: float = 1.0
    Pi_reduced: np.ndarray | None = None
    certificate: Certificate | None = None
    lam: float = math.nan
    s_min: float = math.nan
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def moved(self) -> bool:
        """Whether the centre is not the scenario's target (chapter 10)."""
        return bool(np.any(self.target != self.real_target))

    def as_json(self, mode: str) -> dict:
        """The ``terminal-set --json`` document (see docs/terminal-set.md)."""
        Pi = self.Pi if self.Pi is not None else self.Pi_reduced
        out = {
            "mode": mode,
            "Phi": self.dyn.Phi.tolist(), "D": self.dyn.D.tolist(),
            # without a set for the scenario's box: the largest box that has one, and its set
            "w_bound": (self.w_scale_max * self.dyn.w_bound).tolist(),
            "Pi": None if Pi is None else Pi.tolist(),
            "exists": self.Pi is not None,
            "scenario_w_bound": self.dyn.w_bound.tolist(),
            "w_scale_max": self.w_scale_max,
            "input_rows": self.inputs.H.tolist(), "input_bounds": self.inputs.h.tolist(),
            "speed_rows": self.speeds.H.tolist(), "speed_bounds": self.speeds.h.tolist(),
            "state_rows": self.ranges.H.tolist(), "state_bounds": self.ranges.h.tolist(),
            "state_row_names": list(self.ranges.names),
            "target": self.target.tolist(), "real_target": self.real_target.tolist(),
            "moved": self.moved, "lambda": self.lam, "s_min": self.s_min,
            "K_cl": self.dyn.K.tolist(),
            "notes": list(self.notes),
        }
        if self.certificate is not None:
            out["certificate"] = self.certificate.as_dict()
        return out


def dynamics_of(dt: float, q: float, r: float, w_bound: float) -> ErrorDynamics:
    """The error dynamics of the planner with sample time dt (s), weights q, r, box w_bound."""
    model = extended_model(dt, w_bound)
    K, _ = riccati(model, q, r)
    return error_dynamics(model, K, w_bound)


@dataclass(frozen=True)
class FreeSet:
    """The set without range rows: what the planner carries (the ranges are met by the centre).

    ``ellipsoid`` is None when none exists with the box W; ``w_scale_max`` is then the largest
    scale of W for which one does and ``reduced`` its ellipsoid.
    """

    dyn: ErrorDynamics
    inputs: Rows
    speeds: Rows
    ellipsoid: Ellipsoid | None
    w_scale_max: float
    reduced: Ellipsoid | None

    @property
    def rows(self) -> Rows:
        """The input and speed rows."""
        return self.inputs + self.speeds


@functools.lru_cache(maxsize=32)
def free_set(dt: float, q: float, r: float, w_bound: float, speed_max: float,
             accel_max: float) -> FreeSet:
    """The largest invariant ellipsoid inside the input and speed rows (cached per structure)."""
    dyn = dynamics_of(dt, q, r, w_bound)
    inputs, speeds = input_rows(dyn, accel_max), speed_rows(speed_max)
    e = largest_invariant_ellipsoid(dyn, inputs + speeds)
    if e is not None:
        return FreeSet(dyn, inputs, speeds, e, 1.0, None)
    scale, reduced = largest_disturbance_scale(dyn, inputs + speeds)
    return FreeSet(dyn, inputs, speeds, None, scale, reduced)


def terminal_set(dt: float, q: float, r: float, w_bound: float, speed_max: float,
                 accel_max: float, target: np.ndarray, centres: np.ndarray, radii: np.ndarray,
                 ids: tuple[str, ...] = ()) -> TerminalSet:
    """The terminal set around ``target`` (2,) m against platforms (centres (nE, 2), radii (nE,)).

    The centre is the target, or where :func:`.terminal_target.terminal_centre` moves it (the
    free set does not fit there); the ellipsoid is then the largest invariant one inside the
    input, speed and range rows at that centre (the SDP again, with the range rows), else
    (the solver fails) the free set, which fits there by the rule.
    """
    target = np.asarray(target, float)
    free = free_set(dt, q, r, w_bound, speed_max, accel_max)
    centres = np.asarray(centres, float).reshape(-1, 2)
    radii = np.asarray(radii, float)
    if free.ellipsoid is None:
        ranges = range_rows(target, centres, radii, ids)
        note = (f"no robustly invariant ellipsoid satisfies the input and speed rows with the box "
                f"|w| <= {free.dyn.w_bound.tolist()} m/s^2; the largest box with one is "
                f"{free.w_scale_max:.4f} times it")
        cert = (None if free.reduced is None
                else certify(free.reduced.Pi, free.dyn, free.rows, free.w_scale_max))
        return TerminalSet(free.dyn, None, free.inputs, free.speeds, ranges, target, target,
                           free.w_scale_max, None if free.reduced is None else free.reduced.Pi,
                           cert, notes=(note,))
    Q = free.ellipsoid.Q
    centre = terminal_centre(target, Q[POS, POS], centres, radii)
    ranges = range_rows(centre, centres, radii, ids)
    rows = free.rows + ranges
    exact = largest_invariant_ellipsoid(free.dyn, rows) if len(ranges.h) else free.ellipsoid
    notes: tuple[str, ...] = ()
    if exact is None:  # the free set fits there by the rule
        exact = free.ellipsoid
        notes = ("the SDP with the range rows failed; the set without them, which fits",)
    if np.any(centre != target):
        notes += (f"target moved by {float(np.hypot(*(centre - target))):.2f} m: the set does "
                  "not fit around the real target (chapter 10)",)
    return TerminalSet(free.dyn, exact.Pi, free.inputs, free.speeds, ranges, centre, target,
                       certificate=certify(exact.Pi, free.dyn, rows), lam=exact.lam,
                       s_min=rpi_scale_min(exact.Pi, free.dyn), notes=notes)


def terminal_set_of_scenario(scenario) -> TerminalSet:
    """:func:`terminal_set` of a :class:`~uav_mpc.scenario.Scenario`.

    Against its platforms where it places them at t = 0 (planning radii: range + buffer).
    """
    p, uav = scenario.planner, scenario.uav
    enemies = scenario.enemies
    return terminal_set(p.dt, p.q, p.r, scenario.disturbance_bound, uav.speed_max, uav.accel_max,
                        np.asarray(scenario.target.position, float),
                        np.array([e.position for e in enemies], float).reshape(-1, 2),
                        np.array([e.range + e.buffer for e in enemies], float),
                        tuple(e.id for e in enemies))
