"""The terminal polytope O the planners impose: robustly invariant (LP check), inside E_P."""

import itertools

import numpy as np
import pytest
from scipy.optimize import linprog

from uav_mpc.planners.rows.terminal import invariant_polytope, terminal_polytope
from uav_mpc.terminal import free_set
from uav_mpc.terminal_check import row_maxima

STRUCTURES = [  # dt, q, r, disturbance bound, speed_max, accel_max: thesis-7.1, 5.1, layouts
    (0.2, 1.0, 10.0, 3.0, 60.0, 20.0), (0.5, 1.0, 1.0, 0.0, 60.0, 20.0),
    (0.2, 1.0, 1.0, 2.0, 60.0, 20.0), (0.5, 1.0, 1.0, 3.0, 60.0, 20.0)]


def lp_max(c, G, g):
    res = linprog(-c, A_ub=G, b_ub=g, bounds=[(None, None)] * G.shape[1], method="highs")
    assert res.status == 0
    return -res.fun


@pytest.mark.parametrize("structure", STRUCTURES, ids=lambda s: f"dt{s[0]}-r{s[2]}-w{s[3]}")
def test_the_polytope_is_robustly_invariant_and_inside_the_ellipsoid(structure):
    fs = free_set(*structure)
    poly = terminal_polytope(*structure)
    assert poly is not None
    dyn = fs.dyn
    # robust invariance, row by row: max over poly of g' Phi e plus the worst disturbance <= g_i
    for gi, bi in zip(poly.G, poly.g):
        worst = lp_max(gi @ dyn.Phi, poly.G, poly.g) + np.abs(gi @ dyn.D * dyn.w_bound).sum()
        assert worst <= bi + 1e-6 * max(1.0, abs(bi))
    # inside E_P: poly lies in the base box, whose vertices are on the ellipsoid's boundary
    mu, V = np.linalg.eigh(fs.ellipsoid.Pi)
    base = np.sqrt(mu)[:, None] * V.T
    for gi in np.vstack([base, -base]):
        assert lp_max(gi, poly.G, poly.g) <= 1 / np.sqrt(6) * (1 + 1e-7)  # LP tolerance
    for signs in itertools.product([-1.0, 1.0], repeat=6):
        e = V @ (np.array(signs) / np.sqrt(6) / np.sqrt(mu))
        assert e @ fs.ellipsoid.Pi @ e == pytest.approx(1.0)
    # and the origin, with room: the set is not degenerate
    assert np.all(poly.g > 0)


def test_no_polytope_when_the_minimal_invariant_set_does_not_fit_the_box():
    fs = free_set(0.2, 1.0, 10.0, 3.0, 60.0, 20.0)
    dyn = fs.dyn
    assert invariant_polytope(fs.ellipsoid.Pi, dyn.Phi, dyn.D, 3.0 * dyn.w_bound) is None


def test_the_polytope_rows_reach_the_ellipsoid_where_it_is_widest():
    """poly is not a sliver: without disturbance it reaches the base box's every face (the box
    touches the ellipsoid at its vertices), and with one a good part of the way along each row."""
    fs = free_set(0.5, 1.0, 1.0, 0.0, 60.0, 20.0)
    poly = terminal_polytope(0.5, 1.0, 1.0, 0.0, 60.0, 20.0)
    reach = [lp_max(-poly.G[i], poly.G, poly.g) for i in range(len(poly.g))]
    assert max(reach) > 0.1 / np.sqrt(6)
    assert min(reach) >= (1 - 1e-6) / np.sqrt(6)
    for structure in STRUCTURES:
        poly = terminal_polytope(*structure)
        reach = [lp_max(-gi, poly.G, poly.g) for gi in poly.G]
        assert min(reach) >= 0.3 / np.sqrt(6), structure
    assert np.all(row_maxima(fs.ellipsoid.Pi, poly.G) > 0)
