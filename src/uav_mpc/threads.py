"""How many BLAS threads the planners use: one, in every entry point, unless told otherwise.

Multi-threaded OpenBLAS on the planners' small dense matrices gains nothing and, with two
processes on two cores, spiked single steps of ``uav-mpc simulate`` from milliseconds to
seconds. Every planner therefore solves with ``PlannerSetup.blas_threads`` BLAS
threads (default 1; None leaves BLAS as it is): :func:`blas_limited` wraps
``MpcPlanner.plan``, so the library, ``simulate``, the commands and the ROS planner node all
inherit it. :func:`pin_blas` sets the limit for a whole process (campaign workers, nodes).
"""

from __future__ import annotations

import contextlib
import functools
from typing import Callable, TypeVar

from threadpoolctl import ThreadpoolController

F = TypeVar("F", bound=Callable)
_controller: ThreadpoolController | None = None  # created on first use (scans loaded libraries)


def _blas() -> ThreadpoolController:
    global _controller
    if _controller is None:
        _controller = ThreadpoolController()
    return _controller


def blas_threads(threads: int | None = 1) -> contextlib.AbstractContextManager:
    """Context manager: BLAS runs on ``threads`` threads inside the block (None: unchanged)."""
    if threads is None:
        return contextlib.nullcontext()
    return _blas().limit(limits=threads, user_api="blas")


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
