"""How many BLAS threads the planners use: one, in every entry point, unless told otherwise.

Multi-threaded OpenBLAS on the planners' small dense matrices gains nothing and, with two
processes on two cores, spiked single steps of ``uav-mpc simulate`` from milliseconds to
seconds. Every planner therefore solves with ``PlannerSetup.blas_threads`` BLAS
threads (default 1; None leaves BLAS as it is): :func:`blas_limited` wraps
``MpcPlanner.plan``, so the library, ``simulate``, the commands and the ROS planner node all
inherit it. :func:`pin_blas` sets the limit for a whole process (campaign workers, nodes),
and ``simulate`` holds it over a whole mission.

Entering threadpoolctl's ``limit`` inspects every loaded library (~50 us, more with more
libraries), so :func:`blas_limited` first reads the BLAS libraries' counts (~3 us) and enters
it only when one differs: pinned once, a planning step pays the read alone.
"""

from __future__ import annotations

import contextlib
import functools
from typing import Callable, TypeVar

from threadpoolctl import ThreadpoolController

F = TypeVar("F", bound=Callable)
_controller: ThreadpoolController | None = None  # created on first use (scans loaded libraries)
_blas_only: ThreadpoolController | None = None  # its BLAS libraries, selected once


def _blas() -> ThreadpoolController:
    global _controller
    if _controller is None:
        _controller = ThreadpoolController()
    return _controller


def _blas_libraries() -> ThreadpoolController:
    """The BLAS libraries of :func:`_blas` (selected on first use: the controller scans once)."""
    global _blas_only
    if _blas_only is None:
        _blas_only = _blas().select(user_api="blas")
    return _blas_only


def _runs_on(threads: int) -> bool:
    """Whether every BLAS library of :func:`_blas` already runs on ``threads`` threads."""
    return all(lib.num_threads == threads for lib in _blas_libraries().lib_controllers)


def blas_threads(threads: int | None = 1) -> contextlib.AbstractContextManager:
    """Context manager: BLAS runs on ``threads`` threads inside the block (None: unchanged).

    Left as it is when it runs on ``threads`` already; else limited, and restored on exit.
    """
    if threads is None or _runs_on(threads):
        return contextlib.nullcontext()
    return _blas_libraries().limit(limits=threads, user_api="blas")


def pin_blas(threads: int = 1) -> None:
    """Limit BLAS to ``threads`` threads for the rest of this process."""
    _blas().limit(limits=threads, user_api="blas")


def blas_limited(plan: F) -> F:
    """Decorate a planner method: run it with ``self.setup.blas_threads`` BLAS threads."""
    @functools.wraps(plan)
    def limited(self, *args, **kwargs):
        with blas_threads(self.setup.blas_threads):
            return plan(self, *args, **kwargs)
    return limited  # type: ignore[return-value]


def current_blas_threads() -> list[int]:
    """Threads of every loaded BLAS library, as they are now (for checks and diagnostics)."""
    blas = ThreadpoolController().select(user_api="blas")
    return [lib.num_threads for lib in blas.lib_controllers]
