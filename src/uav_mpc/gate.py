"""What a node accepts from the graph: the expected publisher, the step, bounded volume.

ROS-free: the ROS adapters (``uav_mpc_ros``) feed these classes with publisher ids (DDS GIDs
as bytes) and the node names the graph reports, and act on the answers.

- :class:`SourceMatch`: which publisher of a topic is the expected node's. A lone publisher the
  graph lists under the expected node name is matched and trusted, of several the first to
  send; a newcomer with the same name replaces it only once the matched one has left the graph,
  or has been silent for ``REMATCH_SILENCE_S`` (since its last sample or its match) while the
  newcomer sends (a restarted planner: the dead one lingers in the graph until its DDS lease
  expires, and may have died before its first command).
- :func:`command_rejection`: why the simulator refuses a command (foreign publisher, not for
  the current step, non-finite, outside the acceleration box), or None.
- :class:`Rejections`: counts by reason, for ``/diagnostics`` and ``summary.json``.
- :class:`RateLimit`: a token bucket on wall time, per input topic.
- :func:`bounded_put`: a by-stamp buffer that never holds more than a limit.
- :func:`nearest`: the platforms kept when a picture has more than the limit.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from .assumptions import (
    COMMAND_BOX_TOLERANCE,
    MAX_INPUT_BURST,
    MAX_INPUT_RATE_HZ,
    REMATCH_SILENCE_S,
)

#: Reasons a command is refused, in report order.
FOREIGN = "foreign publisher"
STALE = "for a past step"
AHEAD = "for a future step"
NON_FINITE = "non-finite"
OUT_OF_BOX = "outside the acceleration box"
COMMAND_REASONS = (FOREIGN, STALE, AHEAD, NON_FINITE, OUT_OF_BOX)

#: Reasons any input message is dropped before its node looks at it.
OVERSIZED = "oversized"
RATE = "over the rate limit"
MALFORMED = "undeserialisable"  # bytes of another layout under the topic's type name

#: A SourceMatch that trusts every publisher (replays and tests that feed a node by hand).
ANY = "*"


@dataclass
class Publisher:
    """One publisher of a topic as the graph lists it: fully qualified node name and DDS GID."""

    node: str
    gid: bytes


@dataclass
class SourceMatch:
    """The publisher of one topic that a node trusts: that of node ``expected`` (module docstring).

    ``expected`` is a fully qualified node name (``"/planner"``), or ``ANY``. Times are wall
    seconds (monotonic).
    """

    expected: str
    silence_s: float = REMATCH_SILENCE_S
    matched: bytes | None = None
    last_heard: float = -math.inf  # when the matched publisher last sent, or was matched

    def update(self, publishers: Iterable[Publisher], now: float,
               sender: bytes | None = None) -> str | None:
        """Re-match from the graph's publishers and a sample's ``sender``; a sentence if changed.

        The matched publisher stays while the graph lists it, unless it has been silent for
        ``silence_s`` (since its last sample, or since it was matched) and another publisher
        of the expected name sends. Unmatched, a lone claimant of the name is matched, and of
        several the first to send.
        """
        if self.expected == ANY:
            return None
        gids = [p.gid for p in publishers if p.node == self.expected]
        if self.matched in gids:
            if sender is None or sender == self.matched or sender not in gids:
                return None
            if now - self.last_heard <= self.silence_s:
                return None
            old = self._match(sender, now) or b""
            return (f"{self.expected}: publisher {old.hex()} silent for more than "
                    f"{self.silence_s:g} s; now trusting {sender.hex()}")
        choice = gids[0] if len(gids) == 1 else sender if sender in gids else None
        if choice is None:
            if self.matched is None:
                return None
            old, self.matched = self.matched, None
            return f"{self.expected}: publisher {old.hex()} left; none yet"
        left = self._match(choice, now)
        return f"{self.expected}: trusting publisher {choice.hex()}" + (
            f" (publisher {left.hex()} left)" if left else "")

    def _match(self, gid: bytes, now: float) -> bytes | None:
        old, self.matched, self.last_heard = self.matched, gid, now
        return old

    def trusts(self, gid: bytes) -> bool:
        """Whether messages of publisher ``gid`` are taken."""
        return self.expected == ANY or gid == self.matched

    def identified(self) -> bool:
        """Whether a publisher of the expected node is matched (``ANY``: always)."""
        return self.expected == ANY or self.matched is not None

    def heard(self, gid: bytes, now: float) -> None:
        """Note a message from ``gid`` (for the silence rule)."""
        if gid == self.matched:
            self.last_heard = now


def command_rejection(
    trusted: bool, stamp: int, current: int, u: Sequence[float], accel_max: float
) -> str | None:
    """Why the simulator refuses a command, or None to fly it.

    ``u`` (2,) m/s^2 is stamped ``stamp`` (ns) and arrives at the step stamped ``current`` (ns);
    ``accel_max`` (m/s^2) is the per-axis limit; ``trusted``: from the matched planner.
    """
    if not trusted:
        return FOREIGN
    if stamp < current:
        return STALE
    if stamp > current:
        return AHEAD
    a = np.asarray(u, float)
    if not np.all(np.isfinite(a)):
        return NON_FINITE
    if np.any(np.abs(a) > accel_max + COMMAND_BOX_TOLERANCE):
        return OUT_OF_BOX
    return None


@dataclass
class Rejections:
    """Messages refused, counted by reason; ``changed`` says whether a report is due."""

    counts: Counter = field(default_factory=Counter)
    reported: int = 0

    def add(self, reason: str, n: int = 1) -> None:
        """Count ``n`` more refused for ``reason``."""
        self.counts[reason] += n

    @property
    def total(self) -> int:
        """All refused, whatever the reason."""
        return sum(self.counts.values())

    def changed(self) -> bool:
        """True once per growth of the total (then False until more come)."""
        if self.total == self.reported:
            return False
        self.reported = self.total
        return True

    def text(self) -> str:
        """The counts in words, the most frequent reason first."""
        return ", ".join(f"{n} {r}" for r, n in sorted(self.counts.items(), key=lambda kv: -kv[1]))


@dataclass
class RateLimit:
    """Token bucket: ``rate_hz`` messages per wall second sustained, ``burst`` at once."""

    rate_hz: float = MAX_INPUT_RATE_HZ
    burst: float = MAX_INPUT_BURST
    tokens: float = math.nan
    last: float = math.nan

    def allow(self, now: float) -> bool:
        """Whether one more message may pass at wall time ``now`` (s); it takes a token if so."""
        if math.isnan(self.tokens):
            self.tokens, self.last = self.burst, now
        self.tokens = min(self.burst, self.tokens + (now - self.last) * self.rate_hz)
        self.last = now
        if self.tokens < 1.0:
            return False
        self.tokens -= 1.0
        return True


def bounded_put(by_stamp: dict, stamp: int, value, limit: int) -> int | None:
    """Store ``value`` at ``stamp`` in a buffer of at most ``limit`` entries; the dropped stamp.

    If the buffer then holds more than ``limit``, the entry stamped farthest ahead (possibly
    this one) is dropped and its stamp returned; else None.
    """
    by_stamp[stamp] = value
    if len(by_stamp) <= limit:
        return None
    drop = max(by_stamp)
    del by_stamp[drop]
    return drop


def nearest(positions: np.ndarray, to: np.ndarray, limit: int) -> np.ndarray:
    """Indices of the ``limit`` positions (n, 2) m nearest to ``to`` (2,) m, in their order."""
    if len(positions) <= limit:
        return np.arange(len(positions))
    d = np.linalg.norm(np.asarray(positions, float) - np.asarray(to, float), axis=1)
    d = np.where(np.isfinite(d), d, -1.0)  # a non-finite position is kept: the planner falls back
    return np.sort(np.argsort(d, kind="stable")[:limit])
