"""The rate-limited escape turns, flown heading by heading (their banked arcs in closed form,
the first steps the headings share flown once) are the turns :func:`_turn_step` flies for all
the headings at once, step by step: the same positions (to float tolerance), so the filter
certifies, refuses and chooses the same."""

import numpy as np
import pytest

from uav_mpc.planners import safety
from uav_mpc.planners.safety import Escapes, Reach, best_escape, certify, escape_states

#: An aircraft whose command changes by at most 2.5 m/s^3, flown at 0.2 s, with and without
#: its roll lag; and a J3Cub-like one (slower, a gentler bank and roll).
AIRCRAFT = [
    dict(speed_max=46.0, accel_max=20.0, speed_min=25.0, accel_normal_max=9.8,
         accel_forward_max=2.0, wind=np.array([5.0, -3.0]), jerk_max=2.5, dt=0.2),
    dict(speed_max=46.0, accel_max=20.0, speed_min=25.0, accel_normal_max=9.8,
         accel_forward_max=2.0, wind=np.array([5.0, -3.0]), jerk_max=2.5, dt=0.2, lag=0.4),
    dict(speed_max=30.0, accel_max=6.0, speed_min=16.0, accel_normal_max=5.5,
         accel_forward_max=1.2, wind=np.array([-5.7, 5.7]), jerk_max=4.0, dt=0.2, lag=0.3),
]


def stepwise(self: Escapes, air, u, heads, jerk, times):
    """The turns as :func:`_turn_step` flies them: every heading each step, until all are done."""
    dt, H = self.dt, len(heads)
    vel, cmd = np.tile(air, (H, 1)), np.tile(u, (H, 1))
    ps, vs, us = [np.zeros((H, 2))], [vel], []
    for _ in range(self.turn_steps):
        cmd, done = safety._turn_step(vel, cmd, heads, dt, self, jerk)
        new = vel + dt * cmd
        ps.append(ps[-1] + 0.5 * dt * (vel + new))
        vel = new
        vs.append(vel)
        us.append(cmd)
        if done.all():
            break
    P, V, U = np.stack(ps, 1), np.stack(vs, 1), np.stack(us, 1)
    M = U.shape[1]
    m = np.clip((times / dt).astype(int), 0, M - 1)
    tau = (times - m * dt)[None, :, None]
    pos = P[:, m] + V[:, m] * tau + 0.5 * U[:, m] * tau**2
    sigma = np.hypot(V[:, M, 0], V[:, M, 1])[:, None]
    after = np.maximum(times - M * dt, 0.0)[None, :]
    tau = np.minimum(after, np.maximum(self.speed_max - sigma, 0.0) / self.a_f)
    run = sigma * tau + 0.5 * self.a_f * tau**2 + self.speed_max * (after - tau)
    straight = P[:, M, None] + run[..., None] * heads[:, None]
    return np.where((times > M * dt)[None, :, None], straight, pos)


def states(escapes: Escapes, rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """States x (6,) [p, v, u]: random ones (airspeeds within and beyond the envelope, commands
    within and beyond the limits) and ones recorded along escapes flown from them."""
    out = []
    for i in range(n):
        speed = rng.uniform(0.5, 1.6) * escapes.speed_max if i % 4 == 0 else rng.uniform(
            escapes.speed_min, escapes.speed_max)
        ang = rng.uniform(-np.pi, np.pi)
        v = speed * np.array([np.cos(ang), np.sin(ang)]) + escapes.wind
        u = rng.normal(0, 0.5 * escapes.a_n, 2) * (4 if i % 5 == 0 else 1)
        x = np.concatenate([rng.normal(0, 500, 2), v, u])
        out.append(x)
        if i % 3 == 0:  # recorded: a few steps into an escape towards some heading
            h = rng.normal(size=2)
            out.append(escape_states(x, h / np.hypot(*h), escapes.dt, int(rng.integers(3, 40)),
                                     escapes)[-1])
    return out


@pytest.mark.parametrize("kind", AIRCRAFT)
def test_the_turns_flown_heading_by_heading_are_the_turns_flown_together(kind, monkeypatch):
    escapes = Escapes(**kind)
    xs = states(escapes, np.random.default_rng(7), 150)
    new = [escapes.at(x[:2], x[2:4], x[4:6]) for x in xs]
    monkeypatch.setattr(Escapes, "_ramped", stepwise)
    old = [escapes.at(x[:2], x[2:4], x[4:6]) for x in xs]
    for (p_new, w_new, h_new), (p_old, w_old, h_old) in zip(new, old):
        np.testing.assert_allclose(p_new, p_old, rtol=0, atol=1e-7)
        np.testing.assert_allclose(w_new, w_old, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(h_new, h_old)


@pytest.mark.parametrize("kind", AIRCRAFT)
def test_the_filter_certifies_and_chooses_the_same_escapes(kind, monkeypatch):
    escapes = Escapes(**kind)
    rng = np.random.default_rng(11)
    cases = []
    for x in states(escapes, rng, 40):
        n = int(rng.integers(1, 8))  # platforms around, static and mobile
        reach = Reach(x[:2] + rng.normal(0, 900, (n, 2)), rng.uniform(100, 600, n),
                      np.where(rng.random(n) < 0.5, 0.0, rng.uniform(5, 25, n)))
        h = rng.normal(size=2)
        plan = escape_states(x, h / np.hypot(*h), escapes.dt, 10, escapes)  # a plan to check
        cases.append((x, plan, reach, x[:2] + rng.normal(0, 2000, 2)))

    def decide():
        out = []
        for x, plan, reach, goal in cases:
            v = certify(plan, escapes.dt, reach, escapes, 30.0)
            out.append((v.accepted, v.steps, v.heading,
                        *best_escape(x[:2], x[2:4], reach, escapes, 30.0, goal, x[4:6])))
        return out

    new = decide()
    monkeypatch.setattr(Escapes, "_ramped", stepwise)
    old = decide()
    assert {a for a, *_ in old} == {True, False}  # both verdicts are among the cases
    assert {c for *_, c in old} == {True, False}
    for (acc, k, head, esc, ok), (acc0, k0, head0, esc0, ok0) in zip(new, old):
        assert (acc, k, ok) == (acc0, k0, ok0)
        np.testing.assert_allclose(head, head0, atol=1e-12)
        np.testing.assert_allclose(esc, esc0, atol=1e-12)


@pytest.mark.parametrize("kind", AIRCRAFT)
def test_the_compiled_least_clearance_is_the_least_of_every_sample(kind):
    """It skips samples that cannot be the least: the least it finds is numpy's over them all,
    on escapes flown from random states among random discs (the least often on a disc's edge
    near where the turn passes), and a NaN on a path makes its least NaN as numpy's min does."""
    from uav_mpc.planners.turns import least_clearance

    escapes = Escapes(**kind)
    rng = np.random.default_rng(5)
    for x in states(escapes, rng, 60):
        pos, _, _ = escapes.at(x[:2], x[2:4], x[4:6])
        n = int(rng.integers(1, 9))
        # discs around the escapes' paths: some centred on a path point, some far
        near = pos[rng.integers(0, len(pos), n), rng.integers(0, pos.shape[1], n)]
        reach = Reach(near + rng.normal(0, 300, (n, 2)), rng.uniform(50, 400, n),
                      np.where(rng.random(n) < 0.4, 0.0, rng.uniform(5, 30, n)))
        times = rng.uniform(0, 3) + escapes.times
        sampling = rng.uniform(0, 6, n)
        if rng.random() < 0.1:
            pos[int(rng.integers(len(pos))), int(rng.integers(pos.shape[1]))] = np.nan
        every = (safety._gaps(pos, times, reach) - sampling).min(axis=(1, 2), initial=np.inf)
        least = least_clearance(pos, times, reach.centres, reach.radii, reach.speeds, sampling)
        np.testing.assert_array_equal(least, every)


@pytest.mark.parametrize("kind", AIRCRAFT)
def test_the_compiled_scores_are_numpys_over_every_sample_and_disc(kind):
    """An aircraft's escape scores (compiled: the discs within reach, the start, the turns'
    least clearance, every dash against every disc) are those numpy's arrays give, to the bit,
    with discs near and far, static and mobile, and dashes some discs catch."""
    escapes = Escapes(**kind)
    rng = np.random.default_rng(17)
    dt = safety.SAFETY_CHECK_DT
    kinds = set()
    for x in states(escapes, rng, 60):
        n = int(rng.integers(0, 9))
        reach = Reach(x[:2] + rng.normal(0, 1500, (n, 2)), rng.uniform(50, 500, n),
                      np.where(rng.random(n) < 0.4, 0.0, rng.uniform(5, 45, n)))
        t0, margin = float(rng.uniform(0, 3)), float(rng.uniform(5, 40))
        score, _ = safety._scores(x[:2], x[2:4], t0, reach, escapes, margin, x[4:6])
        pos, w, _ = escapes.at(x[:2], x[2:4], x[4:6])
        times = t0 + escapes.times
        near = safety._within_reach(x[:2], t0, times[-1] - t0 + dt, reach, escapes.speed_max)
        sampling = 0.5 * dt * (escapes.speed_max + near.speeds)
        turn = (safety._gaps(pos, times, near) - sampling).min(axis=(1, 2), initial=np.inf)
        start = (safety._gaps(x[None, None, :2], np.array([t0]), near)[0, 0]
                 - sampling).min(initial=np.inf)
        rho = reach.radii + reach.speeds * times[-1] + margin
        clear = safety.dash_clear(pos[:, -1, None, :] - reach.centres, w[:, None, :], rho,
                                  reach.speeds).all(axis=1)
        least = np.minimum(np.minimum(turn, start), safety.CAUGHT)
        np.testing.assert_array_equal(score, np.where(clear, least, least - 2 * safety.CAUGHT))
        kinds |= set(clear.tolist())
    assert kinds == {True, False}  # dashes clear and caught are among the cases


@pytest.mark.parametrize("kind", AIRCRAFT)
def test_the_compiled_escape_path_is_the_escape_flown_step_by_step(kind):
    """The committed trajectory's escape (an outage's tail, some 300 steps) compiled is
    :func:`escape_states`' law: the same states to float tolerance, from random states."""
    escapes = Escapes(**kind)
    rng = np.random.default_rng(7)
    for x in states(escapes, rng, 24):
        h = rng.normal(size=2)
        h /= np.hypot(*h)
        want = escape_states(x, h, escapes.dt, 300, escapes)
        got = escapes.path(x, h, 300)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
