"""Where a lockstep step's wall time goes, hop by hop, from a single UAV's recording.

Reads ``recording.mcap`` of ``uav-mpc launch`` with the publishers' send times (DDS source
timestamps, this machine's clock) and, per step k of the mission (the first and last few left
out), prints p50, p90 and p99 in ms of:

- ``sim``: the planner's command for t_{k-1} sent -> the simulator's status for t_k sent
  (its wake-up, the plant's step, its messages);
- ``fix -> estimate``: the estimator's hop; ``odom -> picture``: the enemy node's;
- ``inputs -> command``: the later of estimate and picture for t_k -> the command for t_k (the
  planner's wake-up, its plan, its messages before the command);
- ``step``: status for t_k -> status for t_{k+1}.

    .venv/bin/python tools/step_timeline.py runs/t71/recording.mcap
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from uav_mpc_bringup.recording import read
from uav_mpc_ros import interfaces as ifc

EDGE_STEPS = 5  # left out at each end: start-up and the end's grace


def first_sent(path: Path) -> tuple[float, dict[str, dict[int, int]]]:
    """The sample period (s) and, per stack topic with a header, stamp -> its first send time
    (ns)."""
    meta, messages = read(path, publish_time=True)
    sent: dict[str, dict[int, int]] = {}
    for topic, _, time_ns, data in messages:
        if topic == ifc.CLOCK:
            continue
        try:
            stamp = ifc.header_stamp_ns(data)
        except ValueError:
            continue
        sent.setdefault(topic, {}).setdefault(stamp, time_ns)
    return float(meta["dt"]), sent


def hops(dt: float, sent: dict[str, dict[int, int]]) -> dict[str, list[float]]:
    """Each hop's wall times (ms) over the steps that have every message of it."""
    step_ns = ifc.step_ns(1, dt)
    status, cmd = sent.get(ifc.MISSION, {}), sent.get(ifc.COMMAND, {})
    fix, est = sent.get(ifc.POSITION, {}), sent.get(ifc.ESTIMATE, {})
    odom, picture = sent.get(ifc.ODOM, {}), sent.get(ifc.ENEMIES, {})
    out: dict[str, list[float]] = {k: [] for k in (
        "sim", "fix -> estimate", "odom -> picture", "inputs -> command", "step")}
    for s in sorted(status)[EDGE_STEPS:-EDGE_STEPS]:
        if s - step_ns in cmd:
            out["sim"].append(status[s] - cmd[s - step_ns])
        if s in fix and s in est:
            out["fix -> estimate"].append(est[s] - fix[s])
        if s in odom and s in picture:
            out["odom -> picture"].append(picture[s] - odom[s])
        if s in cmd and s in est and s in picture:
            out["inputs -> command"].append(cmd[s] - max(est[s], picture[s]))
        if s + step_ns in status:
            out["step"].append(status[s + step_ns] - status[s])
    return {k: [1e-6 * v for v in vs] for k, vs in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", type=Path)
    args = parser.parse_args()
    dt, sent = first_sent(args.recording)
    for name, ms in hops(dt, sent).items():
        if not ms:
            print(f"{name:<18} no steps")
            continue
        p50, p90, p99 = np.percentile(ms, (50, 90, 99))
        print(f"{name:<18} p50 {p50:7.2f}  p90 {p90:7.2f}  p99 {p99:7.2f} ms  ({len(ms)} steps)")


if __name__ == "__main__":
    main()
