"""ROS domain ids for the ROS tests: never one in use on this machine, never twice in a run.

A test's stack must be alone on its domain: a second simulator, planner or enemy node there (a
process leaked by an earlier test, or another pytest run on this machine) is a second publisher
on the stack's topics, which the guards refuse and the tests then count. :func:`held_domain`
gives an id that

- no earlier test of this pytest process used (so a process an earlier test leaked is never on
  the domain of a later one; ids are not reused until every one of the 232 has been used);
- no other process holds: an exclusive ``fcntl.flock`` on ``LOCK_DIR/<id>.lock``, kept for the
  holder's lifetime, so that concurrent pytest runs on one machine cannot collide;
- nothing is on already: no process whose environment names it, no UDP socket in its port
  range (any DDS participant, whoever started it);

and at release ends what is left on it: processes whose environment names it are given
``LEAK_GRACE_S`` to exit (a node whose launcher was SIGKILLed gets SIGTERM from the kernel),
then killed, and reported as a warning naming them.
"""

from __future__ import annotations

import fcntl
import os
import signal
import tempfile
import time
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from uav_mpc_bringup.soak import processes_with
from uav_mpc_ros.stack import DOMAINS, domain_in_use

LOCK_DIR = Path(tempfile.gettempdir()) / "uav-mpc-ros-domains"
LEAK_GRACE_S = 10.0
_used: list[int] = []  # ids this process has held, oldest first


class LeakedProcessWarning(UserWarning):
    """A process was still on a test's ROS domain after the test: it was killed."""


def processes_on(domain: int) -> dict[int, str]:
    """Live processes (other than this one) whose environment sets ROS_DOMAIN_ID=domain: cmd."""
    return {pid: cmd.replace("\0", " ")[:200]
            for pid, cmd in processes_with(f"ROS_DOMAIN_ID={domain}").items()
            if pid != os.getpid()}


def in_use(domain: int) -> bool:
    """Whether anything is on ``domain``: a process naming it, or a socket in its port range."""
    return bool(processes_on(domain)) or domain_in_use(domain)


def _candidates() -> list[int]:
    """Ids never held by this process (from a pid-dependent start), then the held, oldest first."""
    ids = list(DOMAINS)
    start = (os.getpid() * 7) % len(ids)
    fresh = [d for d in ids[start:] + ids[:start] if d not in _used]
    return fresh + list(_used)


@contextmanager
def held_domain() -> Iterator[int]:
    """A ROS domain id for the ``with`` block (module docstring); what is left on it is ended."""
    LOCK_DIR.mkdir(exist_ok=True)
    for domain in _candidates():
        lock = open(LOCK_DIR / f"{domain}.lock", "w")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:  # another pytest process holds it
            lock.close()
            continue
        if in_use(domain):
            lock.close()
            continue
        if domain in _used:
            _used.remove(domain)
        _used.append(domain)
        try:
            yield domain
        finally:
            try:
                end_leftovers(domain)
            finally:
                lock.close()  # releases the lock
        return
    raise RuntimeError(f"no free ROS domain id in {DOMAINS} (all held or in use)")


def end_leftovers(domain: int) -> dict[int, str]:
    """Give the processes still on ``domain`` LEAK_GRACE_S to exit, kill the rest; warn of them."""
    deadline = time.monotonic() + LEAK_GRACE_S
    left = processes_on(domain)
    while left and time.monotonic() < deadline:
        time.sleep(0.2)
        left = processes_on(domain)
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    if left:
        warnings.warn(LeakedProcessWarning(
            f"left on ROS domain {domain} after the test, killed: "
            + "; ".join(f"{pid} {cmd}" for pid, cmd in left.items())), stacklevel=2)
    return left
