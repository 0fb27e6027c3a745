"""The terminal set E_P (chapter 8): built by the SDP, certified by the exact check.

The check (uav_mpc.terminal_check) solves max (Phi e + D w)' Pi (Phi e + D w) over the ellipsoid
exactly as a trust-region problem per vertex of the box; it shares no code with the SDP.
"""

import json
import math

import numpy as np
import pytest

from uav_mpc.cli import main
from uav_mpc.layouts import draw_layouts
from uav_mpc.model import UPREV, VEL, extended_model, riccati
from uav_mpc.scenario import load_scenario
from uav_mpc.scenarios import scenario_dir
from uav_mpc.terminal import (
    dynamics_of,
    free_set,
    input_rows,
    largest_invariant_ellipsoid,
    speed_rows,
    terminal_set_of_scenario,
)
from uav_mpc.terminal_check import (
    certify_json,
    max_on_ball,
    row_maxima,
    rpi_scale_min,
    worst_level,
)

THESIS = sorted(scenario_dir().glob("thesis-*.yaml"))


def sampled_worst(Pi, Phi, D, w_bound, samples=20000, seed=0):
    """A lower bound on the worst successor level by sampling the sphere and the vertices."""
    rng = np.random.default_rng(seed)
    L = np.linalg.cholesky(np.linalg.inv(Pi))
    z = rng.standard_normal((samples, Pi.shape[0]))
    e = (L @ (z / np.linalg.norm(z, axis=1, keepdims=True)).T).T
    w = w_bound * rng.choice([-1.0, 1.0], size=(samples, len(w_bound)))
    nxt = e @ Phi.T + w @ D.T
    return float(np.max(np.einsum("si,ij,sj->s", nxt, Pi, nxt)))


def widest_on_the_set(Pi, s):
    """Largest |u_prev|, |u| of the feedback and norm(v) over E_P = {e' Pi e <= 1} for scenario s.

    From the thesis's model and its DARE gain (u = u_prev - K_cl e = (Phi e)[4:6], Theorem 5), not
    from the rows the set was built with: max over E_P of c' e is sqrt(c' Pi^-1 c).
    """
    model = extended_model(s.planner.dt, s.disturbance_bound)
    K, _ = riccati(model, s.planner.q, s.planner.r)
    Phi, Q = model.A - model.B @ K, np.linalg.inv(Pi)
    u_prev = np.sqrt(np.diag(Q)[UPREV]).max()
    u_next = np.sqrt(np.einsum("ui,ij,uj->u", Phi[UPREV], Q, Phi[UPREV])).max()
    speed = np.sqrt(np.linalg.eigvalsh(Q[VEL, VEL]).max())
    return u_prev, u_next, speed


def test_the_trust_region_maximum_is_an_upper_bound_that_sampling_reaches():
    rng = np.random.default_rng(1)
    for _ in range(50):
        M = rng.standard_normal((4, 4))
        c = rng.standard_normal(4) * rng.uniform(0, 3)
        exact = max_on_ball(M, c)
        z = rng.standard_normal((20000, 4))
        z /= np.linalg.norm(z, axis=1, keepdims=True)
        sampled = float(np.max(np.sum((z @ M.T + c) ** 2, axis=1)))
        assert sampled <= exact * (1 + 1e-9)
        assert sampled >= 0.97 * exact


def test_the_hard_case_of_the_trust_region_problem_is_exact():
    M = np.diag([2.0, 1.0, 0.5])  # c has no component on the top eigenvector
    c = np.array([0.0, 0.1, 0.0])
    # maximiser z = (mu I - M'M)^-1 M'c with mu = 4: z = (0, 0.1/3, 0) plus the top direction
    z2 = 0.1 / 3
    expected = 4 * (1 - z2**2) + (z2 + 0.1) ** 2
    assert max_on_ball(M, c) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("path", THESIS, ids=lambda p: p.stem)
def test_the_thesis_sets_are_robustly_invariant_and_inside_their_rows(path, tmp_path):
    out = tmp_path / "set.json"
    assert main(["terminal-set", str(path), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    for key, shape in (("Phi", (6, 6)), ("D", (6, 2)), ("w_bound", (2,)), ("Pi", (6, 6)),
                       ("target", (2,))):
        assert np.shape(data[key]) == shape, key
    assert np.shape(data["input_rows"])[1] == 6
    assert len(data["input_bounds"]) == len(data["input_rows"])
    assert len(data["state_rows"]) == len(data["state_bounds"])
    cert = certify_json(data)
    assert cert.level <= 1.0 and cert.row_slack >= 0.0
    if not data["exists"]:  # thesis-6.2: 6 m/s^2 of disturbance; the set of the largest box
        assert 0 < data["w_scale_max"] < 1
        scenario_w = np.asarray(data["scenario_w_bound"])
        assert data["w_bound"] == pytest.approx(data["w_scale_max"] * scenario_w)
    Pi, Phi, D, w = (np.asarray(data[k], float) for k in ("Pi", "Phi", "D", "w_bound"))
    assert sampled_worst(Pi, Phi, D, w) <= cert.level
    # on the whole set the UAV's inputs, and the feedback's, are in the box, its speed in the limit
    s = load_scenario(path)
    u_prev, u_next, speed = widest_on_the_set(Pi, s)
    assert max(u_prev, u_next) <= s.uav.accel_max * (1 + 1e-6) and speed <= s.uav.speed_max
    assert (tmp_path / "set.png").stat().st_size > 10_000


def test_random_layouts_have_certified_sets():
    for s in draw_layouts(6, seed=24, kind="mixed"):
        ts = terminal_set_of_scenario(s)
        assert ts.Pi is not None, s.name
        data = ts.as_json("minmax")
        cert = certify_json(data)
        assert cert.holds, (s.name, cert.line())
        H = np.vstack([ts.inputs.H, ts.speeds.H, ts.ranges.H])
        h = np.concatenate([ts.inputs.h, ts.speeds.h, ts.ranges.h])
        assert np.all(row_maxima(ts.Pi, H) <= h)
        u_prev, u_next, speed = widest_on_the_set(ts.Pi, s)
        assert max(u_prev, u_next) <= s.uav.accel_max * (1 + 1e-6) and speed <= s.uav.speed_max


def test_the_terminal_cost_decreases_inside_the_set():
    """e' P e is a Lyapunov function of Phi (the DARE): Phi' P Phi - P < 0."""
    from uav_mpc.model import extended_model, riccati

    model = extended_model(0.2, 3.0)
    K, P = riccati(model, 1.0, 10.0)
    Phi = model.A - model.B @ K
    assert np.max(np.linalg.eigvalsh(Phi.T @ P @ Phi - P)) < 0
    fs = free_set(0.2, 1.0, 10.0, 3.0, 60.0, 20.0)
    L = np.linalg.cholesky(fs.ellipsoid.Q)
    z = np.random.default_rng(2).standard_normal((2000, 6))
    e = (L @ (z / np.linalg.norm(z, axis=1, keepdims=True)).T).T * 0.99
    V = np.einsum("si,ij,sj->s", e, P, e)
    Vn = np.einsum("si,ij,sj->s", e @ Phi.T, P, e @ Phi.T)
    assert np.all(Vn < V)


def test_without_a_set_for_the_box_the_largest_box_that_has_one_is_reported():
    dyn = dynamics_of(0.2, 1.0, 10.0, 10.0)  # 10 m/s^2 of disturbance against a 20 m/s^2 limit
    rows = input_rows(dyn, 20.0) + speed_rows(60.0)
    assert largest_invariant_ellipsoid(dyn, rows) is None
    fs = free_set(0.2, 1.0, 10.0, 10.0, 60.0, 20.0)
    assert fs.ellipsoid is None and 0 < fs.w_scale_max < 1
    level, _ = worst_level(fs.reduced.Pi, dyn.Phi, dyn.D, dyn.w_bound, fs.w_scale_max)
    assert level <= 1.0
    assert largest_invariant_ellipsoid(dyn, rows, min(1.0, fs.w_scale_max + 0.02)) is None


def test_every_scale_between_s_min_and_one_is_robustly_invariant():
    fs = free_set(0.2, 1.0, 10.0, 3.0, 60.0, 20.0)
    s_min = rpi_scale_min(fs.ellipsoid.Pi, fs.dyn)
    assert 0 < s_min <= 1
    for s in np.linspace(s_min, 1.0, 5):
        level, _ = worst_level(fs.ellipsoid.Pi / s**2, fs.dyn.Phi, fs.dyn.D, fs.dyn.w_bound)
        assert level <= 1.0 + 1e-9
    if s_min > 0.01:
        level, _ = worst_level(fs.ellipsoid.Pi / (0.9 * s_min) ** 2, fs.dyn.Phi, fs.dyn.D,
                               fs.dyn.w_bound)
        assert level > 1.0


def test_a_target_next_to_a_range_is_moved_to_the_nearest_point_where_the_set_fits(tmp_path):
    s = load_scenario(scenario_dir() / "thesis-7.1.yaml")
    from dataclasses import replace

    inner = s.enemies[0]  # at (2500, 3000), range 250: its edge 10 m from the moved target
    target = np.array([2500.0 + 250.0 + 10.0, 3000.0])
    moved = replace(s, target=replace(s.target, position=target))
    ts = terminal_set_of_scenario(moved)
    assert ts.moved and ts.Pi is not None
    shift = np.asarray(ts.target) - target
    assert shift[0] > 0 and abs(shift[1]) < 1e-6  # pushed straight away from the platform
    assert math.hypot(*shift) < 60.0
    assert certify_json(ts.as_json("minmax")).holds
    assert inner.id in " ".join(ts.ranges.names)


def test_the_summary_lists_each_move_of_the_centre_and_its_restoration():
    from uav_mpc.mission import MissionLog, terminal_summary

    log = MissionLog("m", "minmax", 0, 0.2, target=(0.0, 0.0), terminal="ellipsoid")
    rows = [("", math.nan, math.nan), ("dropped", 0.0, 0.0), ("met", 30.0, 0.0),
            ("met", 30.0, 0.0), ("met", 0.0, 0.0)]
    log.trajectory = [dict(t=0.2 * k, terminal=s, terminal_x=x, terminal_y=y)
                      for k, (s, x, y) in enumerate(rows)]
    summary = terminal_summary(log)
    assert summary["terminal_steps"] == 3 and summary["terminal_dropped_steps"] == 1
    assert summary["terminal_first_met_s"] == pytest.approx(0.4)
    assert summary["terminal_target_moves"] == [
        {"t": pytest.approx(0.4), "x": 30.0, "y": 0.0, "distance_m": 30.0, "restored": False},
        {"t": pytest.approx(0.8), "x": 0.0, "y": 0.0, "distance_m": 0.0, "restored": True}]
