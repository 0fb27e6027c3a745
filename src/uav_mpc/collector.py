"""No garbage collection starts inside a planning step: Python's cycle collector waits outside.

CPython's automatic collector runs when allocations pass its thresholds, in whatever code
happens to allocate. A full (generation 2) collection visits every tracked object of the
process: with the objects of nine missions in one process (about 86,000) it takes some 40 ms,
twice a 20 ms step budget, so it would make a step late in whichever mode and stage runs then
(``uav-mpc stress --layouts 3 --seed 5 --time-budget-fraction 0.1 --jobs 1`` shows it).
:func:`collector_paused` holds the automatic collector off for a block; ``MpcPlanner.plan``
runs in it (:func:`paused`), so a collection that falls due during a step runs at the first
allocation after it, between steps. The planner node holds it over the step and its
publishing, so the command goes out first.

A collection that falls due still walks every tracked object of the process, between steps
or, in a caller's timing, right after one: in ``uav-mpc bench`` (about 90,000 objects: numpy,
cvxpy, the recorded flights) a full collection takes 38-55 ms and would land in the step time
of whichever state was being timed. :func:`long_lived_frozen` leaves out of every collection
what is alive when a mission (``simulate``) or a bench starts, as the ROS nodes do for their
start-up (``uav_mpc_ros.spinning.run_node``).
"""

from __future__ import annotations

import contextlib
import functools
import gc
import threading
from typing import Callable, Iterator, TypeVar

F = TypeVar("F", bound=Callable)
_frozen_depth = 0  # nesting of long_lived_frozen blocks: the outermost freezes and unfreezes
_unfreeze_at_exit = True  # whether the outermost block found nothing frozen before it
_frozen_lock = threading.Lock()  # missions flown in threads of one process enter and leave apart


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Context manager: no automatic garbage collection starts inside the block.

    Nested blocks are free: only the outermost turns the collector back on, and only if it was
    on when it entered (a program that disabled it keeps it disabled).
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def paused(step: F) -> F:
    """Decorate a function: it runs with :func:`collector_paused`."""
    @functools.wraps(step)
    def without_collection(*args, **kwargs):
        with collector_paused():
            return step(*args, **kwargs)
    return without_collection  # type: ignore[return-value]


@contextlib.contextmanager
def long_lived_frozen() -> Iterator[None]:
    """Context manager: what is alive on entry is out of the collector's reach inside the block.

    On entry of the outermost block ``gc.freeze()``: what is tracked (modules, the scenario,
    the planner) moves to the permanent generation, which no collection walks; a collection
    inside the block visits the objects made since. No full collection before it: it would walk
    every object of the process (some 165,000 with a JSBSim aircraft's planner, 0.1 s, a
    twentieth of a 90 s mission's CPU at 50x real time) to free the garbage so far, which the
    freeze only holds until the block ends. On exit ``gc.unfreeze()``, so that a long-lived
    process (``stress --jobs 1`` flies many missions) still collects what a finished mission
    left in cycles; unless something had frozen objects before the block (a ROS node's
    start-up, a user's program): ``gc.unfreeze`` would release theirs too, so the block's stay
    frozen with them (and cycles among them are never collected). Blocks in several threads
    count as one (a lock): the first to enter freezes, the last to leave unfreezes.
    """
    global _frozen_depth, _unfreeze_at_exit
    with _frozen_lock:
        if _frozen_depth == 0:
            _unfreeze_at_exit = gc.get_freeze_count() == 0
            gc.freeze()
        _frozen_depth += 1
    try:
        yield
    finally:
        with _frozen_lock:
            _frozen_depth -= 1
            if _frozen_depth == 0 and _unfreeze_at_exit:
                gc.unfreeze()
