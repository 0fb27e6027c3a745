"""Many missions at once, on Dask distributed: the engine of ``uav-mpc campaign`` and ``stress``.

A batch is a list of runs (scenario, mode, noise seed). Each run is one :func:`fly`, reduced
to a row of summary numbers; a run depends only on its own inputs, never on where or in which
order it is flown, and always on single-threaded BLAS (so the same arithmetic everywhere).

Where the runs go (:func:`run_batch`):

- ``jobs == 1`` and no scheduler: in this process, one after the other;
- otherwise on Dask distributed: an embedded ``LocalCluster`` of ``jobs`` worker processes with
  one thread each (the default), or the existing cluster at ``scheduler`` (``tcp://host:8786``).
  A worker that dies takes its running tasks with it; the scheduler re-runs them on another
  worker (up to ``distributed.scheduler.allowed-failures`` deaths per task, then the run's row
  reports ``KilledWorker`` in ``error`` and the batch goes on).
"""

from __future__ import annotations

import csv
import logging
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from .fleet import simulate_fleet, summarise_fleet
from .mission import FINAL_STATUS, summarise
from .scenario import Scenario
from .simulation import simulate
from .threads import blas_threads

#: The aircraft's keys of a row (summary.json's, and the largest bank flown, deg).
AIRCRAFT_KEYS = ("plant", "disturbance_bound_mps2", "tracking_error_p99_mps2",
                 "tracking_error_max_mps2", "bank_max_deg")
#: The terminal constraint's columns (docs/terminal-set.md): its setting, the steps that met it,
#: those it was dropped at, and how often the set's centre moved.
TERMINAL_KEYS = ("terminal", "terminal_steps", "terminal_dropped_steps", "terminal_moves")
#: Everything :func:`fly` puts in a row; campaign.csv and stress.csv choose their columns from it.
ROW_KEYS = ("scenario", "mode", "seed", "reached_target", "min_clearance_m", "violation_steps",
            "relaxed_steps", "fallback_steps", "solve_ms_median", "solve_ms_p99", "time_s",
            "steps", "end_reason", "error", "deadline_steps", "late_steps", "escape_steps",
            *AIRCRAFT_KEYS, *TERMINAL_KEYS, "uavs",
            "min_separation_m", "arrival_spread_s")

Run = tuple[Scenario, str, int]  # scenario, mode, noise seed


def fly(scenario: Scenario, mode: str, seed: int, overrides: dict) -> dict:
    """One mission on single-threaded BLAS, reduced to a row with :data:`ROW_KEYS`.

    An exception becomes the row's ``error`` (numbers empty, reached_target False).
    """
    row: dict[str, Any] = dict.fromkeys(ROW_KEYS, "")
    row.update(scenario=scenario.name, mode=mode, seed=seed)
    try:
        # J workers with multi-threaded BLAS each would oversubscribe the cores
        with blas_threads(1):
            if scenario.is_fleet:
                return _fleet_row(row, simulate_fleet(scenario, mode=mode, seed=seed, **overrides))
            log = simulate(scenario, mode=mode, seed=seed, **overrides)
            s = summarise(log)
    except Exception as exc:  # one bad run must not end the batch; it is reported in the row
        row.update(reached_target=False, error=f"{type(exc).__name__}: {exc}")
        return row
    row.update(
        {
            k: s[k]
            for k in (
                "reached_target",
                "min_clearance_m",
                "violation_steps",
                "relaxed_steps",
                "fallback_steps",
                "time_s",
                "steps",
                "end_reason",
                "deadline_steps",
                "late_steps",
                "escape_steps",
                *AIRCRAFT_KEYS[:-1],
                *TERMINAL_KEYS[:-1],
            )
        },
        terminal_moves=len(s["terminal_target_moves"]),
        bank_max_deg=max(abs(r["roll_deg"]) for r in log.trajectory),
        solve_ms_median=s["solve_ms"]["median"],
        solve_ms_p99=s["solve_ms"]["p99"],
    )
    return row


def _fleet_row(row: dict, log) -> dict:
    """The row of a fleet mission (:class:`~uav_mpc.fleet.FleetLog`): the fleet as one run.

    ``reached_target`` is every UAV's, the counts are summed over the UAVs, ``min_clearance_m``,
    ``time_s`` and ``steps`` the fleet's worst, the step times over every UAV's steps;
    ``end_reason`` the UAVs' distinct reasons joined by ``+``.
    """
    s = summarise_fleet(log)
    uavs = s["uavs"]
    ms = np.array([r["solve_ms"] for m in log.uavs.values() for r in m.trajectory
                   if r["status"] != FINAL_STATUS], float)
    late = [u["late_steps"] for u in uavs]
    row.update(
        reached_target=s["all_reached"], min_clearance_m=s["min_clearance_m"],
        violation_steps=s["violation_steps"],
        relaxed_steps=sum(u["relaxed_steps"] for u in uavs),
        fallback_steps=sum(u["fallback_steps"] for u in uavs),
        deadline_steps=sum(u["deadline_steps"] for u in uavs),
        escape_steps=sum(u["escape_steps"] for u in uavs),
        late_steps=None if None in late else sum(late),
        time_s=max(u["time_s"] for u in uavs), steps=max(u["steps"] for u in uavs),
        end_reason="+".join(dict.fromkeys(u["end_reason"] for u in uavs)),
        solve_ms_median=float(np.median(ms)) if ms.size else None,
        solve_ms_p99=float(np.percentile(ms, 99)) if ms.size else None,
        uavs=len(uavs), min_separation_m=s["min_separation_m"],
        arrival_spread_s=s["arrival_spread_s"])
    return row


def failed_row(scenario: Scenario, mode: str, seed: int, exc: BaseException) -> dict:
    """The row of a run whose worker could not deliver it (e.g. ``KilledWorker``)."""
    return {
        **dict.fromkeys(ROW_KEYS, ""),
        "scenario": scenario.name,
        "mode": mode,
        "seed": seed,
        "reached_target": False,
        "error": f"{type(exc).__name__}: {exc}",
    }


@contextmanager
def dask_client(jobs: int, scheduler: str | None = None) -> Iterator:
    """A ``distributed.Client`` of the cluster at ``scheduler``, or of an embedded cluster.

    The embedded LocalCluster has ``jobs`` worker processes, one thread each (closed on exit).
    """
    from distributed import Client, LocalCluster

    if scheduler:
        try:  # within distributed.comm.timeouts.connect (30 s unless configured)
            client = Client(scheduler)
        except (OSError, ValueError) as exc:  # unreachable, or not an address
            raise ValueError(
                f"--scheduler: cannot reach a Dask scheduler at {scheduler!r}: {exc}") from None
        with client:
            yield client
        return
    with (
        LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # its HTTP server on a free port: batches run side by side
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def run_batch(
    runs: Sequence[Run],
    jobs: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "batch",
    on_row: Callable[[dict], None] | None = None,
    overrides: dict | None = None,
) -> list[dict]:
    """Fly every run; return the rows in the order of ``runs``.

    Parameters
    ----------
    runs : (scenario, mode, seed) triples.
    jobs : worker processes of the embedded cluster (1 and no scheduler: in this process).
    scheduler : address of an existing Dask scheduler; ``jobs`` is then ignored.
    progress : a tqdm bar on stderr, with the count of runs that violated or failed.
    on_row : called with each row as soon as its run finishes (in completion order).
    overrides : :class:`~uav_mpc.planners.PlannerSetup` fields for every run.
    """
    overrides = overrides or {}
    rows: list[dict | None] = [None] * len(runs)
    bar = tqdm(total=len(runs), desc=desc, unit="run", disable=not progress)
    violating = 0

    def done(i: int, row: dict) -> None:
        nonlocal violating
        rows[i] = row
        violating += bool(row["error"]) or bool(row["violation_steps"])
        if on_row:
            on_row(row)
        bar.set_postfix(violating_or_failed=violating, refresh=False)
        bar.update()

    try:
        if jobs <= 1 and not scheduler:
            for i, (s, m, seed) in enumerate(runs):
                done(i, fly(s, m, seed, overrides))
        else:
            _run_on_dask(runs, jobs, scheduler, overrides, done)
    finally:
        bar.close()
    return [row for row in rows if row is not None]  # every run has reported


def _run_on_dask(
    runs: Sequence[Run],
    jobs: int,
    scheduler: str | None,
    overrides: dict,
    done: Callable[[int, dict], None],
) -> None:
    from distributed import as_completed

    with dask_client(jobs, scheduler) as client:
        # pure=False: every run is its own task, even when two runs share their inputs
        futures = {
            client.submit(fly, s, m, seed, overrides, pure=False): i
            for i, (s, m, seed) in enumerate(runs)
        }
        for f in as_completed(futures):
            i = futures[f]
            try:
                done(i, f.result())
            except Exception as exc:  # the task's workers kept dying (KilledWorker) or it was lost
                done(i, failed_row(*runs[i], exc))


class CsvAppender:
    """Appends rows to ``path`` as they come (header ``columns`` first), flushed after each row.

    Keys of a row that are not columns are left out.
    """

    def __init__(self, path: Path, columns: Sequence[str]):
        self.fh = Path(path).open("w", newline="")
        self.writer = csv.DictWriter(self.fh, fieldnames=list(columns), extrasaction="ignore")
        self.writer.writeheader()

    def __call__(self, row: dict) -> None:
        """Write one row and flush it to disk."""
        self.writer.writerow(_formatted(row))
        self.fh.flush()

    def close(self) -> None:
        """Close the file."""
        self.fh.close()


def _formatted(row: dict) -> dict:
    return {
        k: (f"{v:.9g}" if isinstance(v, (float, np.floating)) else "" if v is None else v)
        for k, v in row.items()
    }


def write_rows(rows: list[dict], path: Path, columns: Sequence[str]) -> None:
    """A CSV file of ``rows`` with ``columns``."""
    out = CsvAppender(path, columns)
    for r in rows:
        out(r)
    out.close()
