"""A fixed-wing aircraft's flight envelope as linear rows along the predicted track.

The double integrator (4.4) lets the planner take any acceleration in any direction and any
speed down to zero. A fixed-wing aircraft flies between a minimum and a maximum airspeed,
turns by banking (normal acceleration g tan(phi_max) at its bank limit), changes speed only by
what thrust and drag give (small tangential limits) and needs time to roll (a rate limit on the
command). These rows add that envelope to every mode.

Along the reference track (the reference path of the step, or the straight line at the
current velocity) let W (2,) be the steady wind (m/s, ENU, where the air moves to), ``t_k`` the
unit vector of the reference air velocity at step k (reference ground velocity minus W; the
current estimate's at k = 0) and ``n_k`` its left normal. On the extended state (model.py):

    speed_min  <=  t_k . (v_k - W)  <=  air_speed_max      k = 1..N   (airspeed, along track)
    |n_k . u_k| <= accel_normal_max                         k = 0..N-1 (the bank limit)
    -accel_brake_max <= t_k . u_k <= accel_forward_max       k = 0..N-1 (thrust and drag)
    |du_k| <= jerk_max dt   per axis                        k = 0..N-1 (the roll rate)

Approximations (documented, each conservative or covered by the measured disturbance bound):

- ``t_k . a >= speed_min`` implies |a| >= speed_min: an inner approximation of the non-convex
  speed floor, exact when the plan flies along its reference track. The upper airspeed row is
  along track only; the static speed polygon bounds the ground speed by ``speed_max``.
- The direction t_k is the reference's, not the plan's own: the along-plan iterations
  re-linearise about the plan, so a turn of the plan moves t_k with it.
- Reachability: the airspeed bound at step k is relaxed to what the aircraft can reach by
  then, the last command's tangential part ramped at half of ``jerk_max`` towards half of the
  tangential limits (a command still braking, or an estimate already slower than
  ``speed_min``, cannot be undone at once), and the first increment may take the command back
  into the envelope beyond ``jerk_max`` dt; so the rows never make a problem infeasible by
  themselves.
- The rows bound the planned inputs and are not tightened by the disturbance (minmax): the
  first input, the one flown, has no disturbance before it; the shortfall of later steps is
  re-planned each step. Roll lag is not modelled: it is part of the tracking error w that
  ``uav-mpc envelope`` measures and the robust planner's disturbance bound covers.
"""

from __future__ import annotations

import numpy as np

from ...assumptions import SAFETY_ENVELOPE_DRIFT_M
from ...model import NX, POS, UPREV, VEL
from ..step import RowBlock, StepData

#: Below this reference airspeed (m/s) a step's track direction is taken from the step before
#: it (from the direction to the goal at step 0): a UAV at rest has no track.
_TRACK_SPEED_FLOOR = 0.5
#: Fraction of the tangential limits the reachability relaxation assumes (module docstring).
_REACH_FRACTION = 0.5


class EnvelopeRows:
    """The envelope rows A v <= b of one planner (module docstring), built each step: hard.

    A row builder of :data:`..pipeline.ROW_BUILDERS`. Parameters: the ``planner``, whose set-up
    (speed_min, accel_normal_max, accel_forward_max, accel_brake_max, jerk_max, air_speed_max,
    wind, dt, horizon) and predictions (the maps of e0 and v) it reads.
    """

    name = "envelope"

    def __init__(self, planner):
        self.planner = planner
        setup, pred = planner.setup, planner.pred
        self.setup = setup
        N = setup.horizon
        self.wind = np.asarray(setup.wind, float)
        Se = pred.Se.reshape(N, NX, -1)
        self._Se_vel, self._Se_u = Se[:, VEL], Se[:, UPREV]  # (N, 2, 2N): v_1..v_N, u_0..u_{N-1}
        self._Te = pred.Te
        self._Su, self._Tu = pred.Su, pred.Tu
        self.speed_rows = setup.speed_min > 0 or setup.air_speed_max is not None
        self.accel_rows = any(getattr(setup, f) is not None for f in
                              ("accel_normal_max", "accel_forward_max", "accel_brake_max"))
        self.rate_rows = setup.jerk_max is not None
        # the tangential limits (m/s^2) the reachability relaxation uses: the box's without rows
        self._forward = (setup.accel_max if setup.accel_forward_max is None
                         else setup.accel_forward_max)
        self._brake = (setup.accel_max if setup.accel_brake_max is None
                       else setup.accel_brake_max)
        # the ramps of the tracks' turn (_reachable) and of the airspeeds (rows_at), steps 1..N
        steps = setup.dt * np.arange(1, N + 1)
        if self.rate_rows:
            self._heading_ramp = np.sqrt(2.0) * setup.jerk_max * setup.dt * np.arange(1, N + 1)
            self._speed_ramp = _REACH_FRACTION * setup.jerk_max * steps
        else:
            self._speed_ramp = np.full(N, np.inf)

    @property
    def active(self) -> bool:
        """Whether the set-up has any envelope row."""
        return self.speed_rows or self.accel_rows or self.rate_rows

    def tracks(self, x: np.ndarray, ref: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Unit track directions t_0..t_N (N+1, 2) of the reference air velocity.

        ``x`` (6,) the estimate, ``ref`` (N, 2) the reference positions p_1..p_N (m), ``goal``
        (2,) m where the step steers (the direction at rest).
        """
        dt = self.setup.dt
        vel = np.empty((len(ref) + 1, 2))  # the reference's ground velocities, then the air's
        vel[0] = x[VEL]
        vel[1] = ref[0] - x[POS]
        vel[2:] = ref[1:] - ref[:-1]
        vel[1:] /= dt
        vel -= self.wind
        speed = np.hypot(vel[:, 0], vel[:, 1])
        ok = speed > _TRACK_SPEED_FLOOR
        if ok.all():  # a track at every step (an aircraft in flight)
            return self._reachable(vel / speed[:, None], x, float(speed[0]))
        d = goal - x[POS]
        rest = d / np.hypot(*d) if np.hypot(*d) > 0 else np.array([1.0, 0.0])
        unit = np.where(ok[:, None], vel / np.where(ok, speed, 1.0)[:, None], rest)
        last = np.maximum.accumulate(np.where(ok, np.arange(len(ok)), -1))  # forward fill
        t = np.where((last >= 0)[:, None], unit[np.maximum(last, 0)], rest)
        return self._reachable(t, x, float(speed[0]))

    def _reachable(self, t: np.ndarray, x: np.ndarray, airspeed: float) -> np.ndarray:
        """The tracks t (N+1, 2) turned no faster than the aircraft can from its last command.

        The reference (the last solved plan) may turn one way while the last command (an escape,
        a fallback) turns the other: the heading of step k is kept within what the normal
        acceleration reaches, the last command's normal part ramped at jerk_max towards the
        limit, at the current airspeed; else the speed rows along it cannot be met.
        """
        s = self.setup
        if not self.rate_rows or airspeed <= _TRACK_SPEED_FLOOR:
            return t
        limit = s.accel_normal_max if s.accel_normal_max is not None else s.accel_max
        n0 = np.array([-t[0, 1], t[0, 0]])
        last = float(n0 @ x[UPREV])
        ramp = self._heading_ramp[:len(t) - 1]
        lo = np.maximum(-limit, last - ramp) * s.dt / airspeed  # heading change per step, rad
        hi = np.minimum(limit, last + ramp) * s.dt / airspeed
        psi = np.arctan2(t[:, 1], t[:, 0])
        turn = psi[1:] - psi[:-1]
        if (np.abs(turn) < np.pi).all():  # nothing to unwrap: np.unwrap's adds of 0.0, here
            psi[1:] += 0.0
            turn = psi[1:] - psi[:-1]
        else:
            psi = np.unwrap(psi)
            turn = np.diff(psi)
        psi_lo, psi_hi = psi[0] + np.cumsum(lo), psi[0] + np.cumsum(hi)
        psi[1:] = np.minimum(np.maximum(psi[0] + np.cumsum(turn), psi_lo), psi_hi)
        out = np.empty((len(t), 2))
        np.cos(psi, out=out[:, 0])
        np.sin(psi, out=out[:, 1])
        return out

    def rows(self, step: StepData) -> RowBlock:
        """The rows at ``step`` along its reference path (default: the planner's).

        No rows when the envelope is inactive.
        """
        if not self.active:
            return RowBlock(np.zeros((0, 2 * self.setup.horizon)), np.zeros(0))
        p = self.planner
        ref = p.reference_path(step.x) if step.ref is None else step.ref
        return RowBlock(*self.rows_at(step.x, step.e0, ref, p.x_ref[:2]))

    def rows_at(self, x: np.ndarray, e0: np.ndarray, ref: np.ndarray, goal: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """The rows A (m, 2N), b (m,).

        At the estimate x (6,), error e0 (6,), along the reference ref (N, 2).
        """
        s, N = self.setup, self.setup.horizon
        t = self.tracks(x, ref, goal)
        normal = np.empty_like(t)
        normal[:, 0], normal[:, 1] = -t[:, 1], t[:, 0]
        free = (self._Te @ e0).reshape(N, NX)
        A, b = [], []
        air0 = float(t[0] @ (x[VEL] - self.wind))

        def along(dirs: np.ndarray, M: np.ndarray, f: np.ndarray, upper: np.ndarray) -> None:
            """Rows dirs_k . (M_k v + f_k) <= upper_k."""
            A.append(np.einsum("kd,kdv->kv", dirs, M))
            b.append(upper - np.einsum("kd,kd->k", dirs, f))

        if self.speed_rows:
            tk, fv = t[1:], free[:, VEL]
            wind_along = tk @ self.wind
            # what the airspeed can reach by each step: the last command's tangential part
            # ramped at (a fraction of) jerk_max towards (a fraction of) the tangential limits
            last = float(t[0] @ x[UPREV])
            ramp = self._speed_ramp
            if s.speed_min > 0:
                up = np.minimum(_REACH_FRACTION * self._forward, last + ramp)
                floor = np.minimum(s.speed_min, air0 + s.dt * np.cumsum(up))
                along(-tk, self._Se_vel, fv, -(floor + wind_along))
            if s.air_speed_max is not None:
                down = np.maximum(-_REACH_FRACTION * self._brake, last - ramp)
                top = np.maximum(s.air_speed_max, air0 + s.dt * np.cumsum(down))
                along(tk, self._Se_vel, fv, top + wind_along)
        if self.accel_rows:
            tk, nk, fu = t[:-1], normal[:-1], free[:, UPREV]
            if s.accel_normal_max is not None:
                cap = np.full(N, s.accel_normal_max)
                along(nk, self._Se_u, fu, cap)
                along(-nk, self._Se_u, fu, cap)
            if s.accel_forward_max is not None:
                along(tk, self._Se_u, fu, np.full(N, s.accel_forward_max))
            if s.accel_brake_max is not None:
                along(-tk, self._Se_u, fu, np.full(N, s.accel_brake_max))
        if self.rate_rows:
            du = self._Tu @ e0  # (2N,) the increments' free part
            step = np.full(2 * N, s.jerk_max * s.dt)
            step[:2] += self._outside(x[UPREV], t[0], normal[0])
            A += [self._Su, -self._Su]
            b += [step - du, step + du]
        return np.vstack(A), np.concatenate(b)

    def project(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The command u (2,) m/s^2 moved into the acceleration and rate rows.

        At the estimate x (6,).

        The fallback's feedback knows no envelope: its tangential and normal parts on the current
        track are clipped to the limits, then its increment to jerk_max dt (plus the way back
        into the envelope, as the rows allow).
        """
        s = self.setup
        air = x[VEL] - self.wind
        speed = float(np.hypot(*air))
        t = air / speed if speed > _TRACK_SPEED_FLOOR else np.array([1.0, 0.0])
        n = np.array([-t[1], t[0]])
        inf = np.inf
        ut = float(np.clip(t @ u, -(s.accel_brake_max or inf), s.accel_forward_max or inf))
        un = float(np.clip(n @ u, -(s.accel_normal_max or inf), s.accel_normal_max or inf))
        u = ut * t + un * n
        if self.rate_rows:
            step = s.jerk_max * s.dt + self._outside(x[UPREV], t, n)
            u = x[UPREV] + np.clip(u - x[UPREV], -step, step)
        return u

    def flyable(self, states: np.ndarray, drift: float = SAFETY_ENVELOPE_DRIFT_M) -> int:
        """How many leading steps of a plan the aircraft can fly: states (N+1, 6) x_0..x_N.

        The excess e_i (m/s^2) of each input u_i (on x_{i+1}) outside the acceleration rows on
        the plan's own track (its air velocity at x_i: the rows hold it on the reference's),
        integrated twice, is the drift by step k, dt^2 sum_{i<k} (k - i - 1/2) e_i (m); the
        steps whose drift stays within ``drift`` m count. N when no acceleration row is set.
        """
        s = self.setup
        N = len(states) - 1
        if not self.accel_rows or N < 1:
            return N
        inf = np.inf
        air = states[:-1, VEL] - self.wind
        ax, ay = air[:, 0], air[:, 1]
        speed = np.maximum(np.hypot(ax, ay), _TRACK_SPEED_FLOOR)
        tx, ty = ax / speed, ay / speed
        ux, uy = states[1:, UPREV.start], states[1:, UPREV.start + 1]
        # t . u and n . u (n = (-t_y, t_x)), summed from 0.0 up as np.einsum does: the same bits
        ut, un = 0.0 + tx * ux + ty * uy, 0.0 + -ty * ux + tx * uy
        lo, hi = -(s.accel_brake_max or inf), s.accel_forward_max or inf
        cap = s.accel_normal_max or inf
        if drift >= 0 and (ut >= lo).all() and (ut <= hi).all() and (np.abs(un) <= cap).all():
            return N  # no input outside the rows: no drift
        et = ut - np.minimum(np.maximum(ut, lo), hi)
        en = un - np.minimum(np.maximum(un, -cap), cap)
        excess = np.hypot(et, en)
        k = np.arange(1, N + 1)
        moved = s.dt**2 * ((k - 0.5) * np.cumsum(excess) - np.cumsum(np.arange(N) * excess))
        ok = moved <= drift
        return N if ok.all() else int(np.argmin(ok))

    def _outside(self, u: np.ndarray, t: np.ndarray, n: np.ndarray) -> np.ndarray:
        """How far (2,) per axis, m/s^2, the previous command u lies outside the accel rows."""
        s = self.setup
        inf = np.inf
        ut = min(max(float(t @ u), -(s.accel_brake_max or inf)), s.accel_forward_max or inf)
        un = min(max(float(n @ u), -(s.accel_normal_max or inf)), s.accel_normal_max or inf)
        return np.abs(u - (ut * t + un * n))
