"""Which step a planner plans, from inputs that arrive one message at a time (ROS-free).

The planner node (planner_pkg) feeds every input it hears into an :class:`InputScheduler`, keyed
by its stamp (integer ns, the mission time t_k of the step it belongs to): the state estimate,
the platforms, the simulator's RUNNING statuses and the commands applied from each step. The
scheduler says which step to plan next and from what, whether the inputs have gone stale, and
predicts the newest estimate forward for the fallback. Time is the stamps' time only.

Rules:

- A step is planned when it has an estimate and the platforms of its stamp and is newer than
  the last planned one; once a simulator is heard (a mission status), the step must also be
  announced RUNNING, and, but for step 0 (which the simulator waits for however long), while
  this process listens (not the latched past a restarted planner receives), with the command
  applied before it known. So a restarted planner plans from the next step announced.
- At most ``max_pending`` inputs of each kind wait (uav_mpc.gate.bounded_put): beyond it the one
  stamped farthest ahead is dropped, and the input method returns False for the caller to count.
- "Now" is the newest step announced live: by the simulator, or without one by the newest
  estimate or platforms. An input whose newest stamp is more than STALE_PERIODS sample periods
  older than now (and than the first live step) is stale.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .assumptions import MAX_PENDING_STAMPS
from .clock import step_ns
from .gate import bounded_put
from .model import NU, UPREV, ExtendedModel
from .planners import EnemyObservation

#: An input more than this many sample periods older than now is stale: one missing sample can
#: be a late message, two in a row mean its publisher has stopped or fallen behind (the
#: simulator likewise reports an error once the planner is silent for more than two periods).
STALE_PERIODS = 2


def _newest(by_stamp: dict, t: int) -> int:
    """The newest stamp at or before t, or -1."""
    return max((s for s in by_stamp if s <= t), default=-1)


def _since_newest(by_stamp: dict, t: int) -> dict:
    """The entries after t and the newest at or before it."""
    newest = _newest(by_stamp, t)
    return {s: v for s, v in by_stamp.items() if s > t or s == newest}


@dataclass
class Stale:
    """Stale inputs at stamp ``t``: their names and each input's newest stamp (-1: none)."""

    t: int
    names: list[str]
    newest: dict[str, int]


@dataclass
class InputScheduler:
    """The planner's inputs by stamp and the rules of the module docstring. ``dt`` in s."""

    dt: float
    max_pending: int = MAX_PENDING_STAMPS  # inputs of each kind held at most
    last_stamp: int = -1  # the step planned last
    running: dict[int, int] | None = None  # stamp -> step announced RUNNING (None: no simulator)
    live: set[int] = field(default_factory=set)  # RUNNING stamps announced while listening
    now: int = -1  # newest step announced live
    first_live: int | None = None
    t0: int = 0  # stamp of the mission's step 0 (from the statuses)
    estimates: dict[int, np.ndarray] = field(default_factory=dict)  # stamp -> [x, y, vx, vy]
    covariances: dict[int, np.ndarray] = field(default_factory=dict)  # stamp -> (6, 6), if given
    enemies: dict[int, list[EnemyObservation]] = field(default_factory=dict)
    applied: dict[int, np.ndarray] = field(
        default_factory=dict
    )  # stamp -> command applied from it

    @property
    def dt_ns(self) -> int:
        """The sample period in ns."""
        return step_ns(1, self.dt)

    def mission_time(self, stamp: int) -> float:
        """Mission time (s) of a stamp, once a status told where step 0 is."""
        return (stamp - self.t0) * 1e-9

    # --- inputs ---------------------------------------------------------------------------

    def _hold(self, by_stamp: dict, stamp: int, value) -> tuple[bool, bool]:
        """Keep an input within max_pending: (whether any was dropped, whether this one stays)."""
        dropped = bounded_put(by_stamp, stamp, value, self.max_pending)
        return dropped is not None, dropped != stamp

    def estimate(self, stamp: int, xv: np.ndarray, live: bool,
                 covariance: np.ndarray | None = None) -> bool:
        """The estimate [x, y, vx, vy] (m, m/s) at stamp; ``live``: published while listening.

        ``covariance``: its (6, 6) covariance over the extended state (m^2, (m/s)^2, ...).
        Returns False if an estimate was dropped (max_pending), as do the other inputs.
        """
        dropped, kept = self._hold(self.estimates, stamp, np.asarray(xv, float))
        if kept:
            if covariance is not None:
                self.covariances[stamp] = np.asarray(covariance, float)
            self._heard(stamp, live, announces=self.running is None)
        return not dropped

    def platforms(self, stamp: int, enemies: list[EnemyObservation], live: bool) -> bool:
        """The platforms as the planner sees them at stamp."""
        dropped, kept = self._hold(self.enemies, stamp, enemies)
        if kept:
            self._heard(stamp, live, announces=self.running is None)
        return not dropped

    def status(self, stamp: int, step: int, running: bool, live: bool) -> bool:
        """A mission status of the simulator: step k at stamp, RUNNING or not."""
        self.running = self.running or {}
        if not running:
            return True
        dropped, kept = self._hold(self.running, stamp, step)
        if kept:
            self.t0 = stamp - step_ns(step, self.dt)
            if self._heard(stamp, live, announces=True):
                self.live.add(stamp)
                self.live &= self.running.keys()
        return not dropped

    def command_applied(self, stamp: int, u: np.ndarray) -> bool:
        """The command (2,) m/s^2 the simulator applied from stamp (overrides our own)."""
        dropped, _ = self._hold(self.applied, stamp, np.asarray(u, float))
        return not dropped

    def command_sent(self, stamp: int, u: np.ndarray) -> None:
        """Our command for stamp: the applied one until the simulator says otherwise."""
        self.applied.setdefault(stamp, u)

    def _heard(self, stamp: int, live: bool, announces: bool) -> bool:
        if announces and live:
            self.now = max(self.now, stamp)
            self.first_live = stamp if self.first_live is None else min(self.first_live, stamp)
        return live

    def position_near(self, stamp: int) -> np.ndarray | None:
        """The estimated position (2,) m at stamp, else the newest estimate's, or None."""
        if stamp in self.estimates:
            return self.estimates[stamp][:2]
        return self.estimates[max(self.estimates)][:2] if self.estimates else None

    # --- what to plan ---------------------------------------------------------------------

    def applied_before(self, t: int) -> np.ndarray | None:
        """The command applied from the step before stamp t (m/s^2), if known."""
        before = [s for s in self.applied if s < t]
        if not before or t - max(before) > 1.5 * self.dt_ns:
            return None
        return self.applied[max(before)]

    def may_plan(self, t: int) -> bool:
        """Whether the simulator lets step t be planned (module docstring)."""
        if self.running is None:
            return True
        if t not in self.running:
            return False
        return self.running[t] == 0 or (t in self.live and self.applied_before(t) is not None)

    def next_step(self) -> tuple[int, np.ndarray, list[EnemyObservation]] | None:
        """The newest plannable step: (stamp, x (6,) with previous input, platforms), or None."""
        ready = [t for t in self.estimates
                 if t in self.enemies and t > self.last_stamp and self.may_plan(t)]
        if not ready:
            return None
        stamp = max(ready)
        return stamp, self._extended(stamp), self.enemies[stamp]

    def _extended(self, te: int) -> np.ndarray:
        prev = self.applied_before(te)
        return np.concatenate([self.estimates[te], np.zeros(NU) if prev is None else prev])

    def stale(self) -> Stale | None:
        """The stale inputs at now, if any (and now is not planned yet)."""
        t = self.now
        if t <= self.last_stamp or self.first_live is None:
            return None
        limit = t - STALE_PERIODS * self.dt_ns
        newest = {
            "estimate": _newest(self.estimates, t),
            "enemy picture": _newest(self.enemies, t),
        }
        names = [name for name, te in newest.items() if max(te, self.first_live) < limit]
        return Stale(t, names, newest) if names else None

    def predicted(self, t: int, model: ExtendedModel) -> np.ndarray | None:
        """The newest estimate predicted to stamp t with the commands since (A.1), or None."""
        te = _newest(self.estimates, t)
        if te < 0:
            return None
        x = self._extended(te)
        applied = [self.applied[s] for s in sorted(self.applied) if te <= s < t]
        for i in range(round((t - te) / self.dt_ns)):
            x = model.propagate(x, applied[i] if i < len(applied) else x[UPREV])
        return x

    def take(self, stamp: int) -> None:
        """Make stamp the step being planned: forget older inputs but the newest."""
        self.last_stamp = stamp
        self.estimates = _since_newest(self.estimates, stamp)
        self.covariances = {t: P for t, P in self.covariances.items() if t in self.estimates}
        self.enemies = _since_newest(self.enemies, stamp)
        if self.running is not None:
            self.running = {t: k for t, k in self.running.items() if t > stamp}
            self.live = {t for t in self.live if t > stamp}
        keep = min(stamp, _newest(self.estimates, stamp)) - 2 * self.dt_ns
        self.applied = {t: u for t, u in self.applied.items() if t >= keep}
