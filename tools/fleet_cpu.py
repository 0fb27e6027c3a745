"""Where a fleet's lockstep step goes: CPU time per process of the stack per sample step.

Flies ``uav-mpc launch SCENARIO --mode MODE --record OUT`` (a copy of the scenario cut to
``--max-time`` s) and reads each process's CPU time (``/proc/<pid>/stat``, user + system) while
it flies: the launcher (its recorder) and every node it starts, and how often each process
went to sleep and was woken (its threads' voluntary context switches, ``/proc/<pid>/task/*/
status``: a wake-up for a message costs far more CPU than the message on a shared machine).
Start-up (imports, discovery) is left out: the figures are the difference between the
launcher's first progress line once the mission flies and the end of the mission, per step in
between. Prints one line per role (a UAV's planner and estimator: their sum and the mean over
the UAVs) with its CPU and wake-ups per step, the total CPU per step,
the wall time per step and the real-time factor over the same steps, and what 2 cores would
allow at most (the step period over the total CPU per step, times 2):

    nice -n 10 .venv/bin/python tools/fleet_cpu.py scenarios/fleet-10.yaml --max-time 60
    nice -n 10 .venv/bin/python tools/fleet_cpu.py scenarios/fleet-10.yaml --max-time 60 --compose
    nice -n 10 .venv/bin/python tools/fleet_cpu.py scenarios/thesis-7.1.yaml --mode minmax \
        --max-time 600 -- --plant jsbsim --aircraft J3Cub --fit-aircraft --wind 8,135 \
        --turbulence light

A composed UAV's process (``--compose``, planner_pkg.uav_node) counts as ``uav_node``, the
world's (uav_mpc_bringup.world_node) as ``world_node``.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import yaml

TICK_S = os.sysconf("SC_CLK_TCK")
PROGRESS = re.compile(r"^\s+t = ([0-9.]+) s \(step (\d+)\)")
ENDED = re.compile(r"^mission ended at t = ([0-9.]+) s \(step (\d+)\)")


def cpu_s(pid: int) -> float | None:
    """User + system CPU time (s) of process ``pid`` so far, or None if it has gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / TICK_S


def wakes(pid: int) -> int | None:
    """Voluntary context switches of process ``pid``'s threads so far (each a sleep that ended
    in a wake-up), or None if it has gone."""
    total = 0
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            for line in (task / "status").read_text().splitlines():
                if line.startswith("voluntary_ctxt_switches:"):
                    total += int(line.split()[1])
    except OSError:
        return None
    return total


def children(pid: int) -> dict[int, str]:
    """The processes whose parent is ``pid``, by pid: their role (``<ns>/<node>``)."""
    out = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            if ppid != pid:
                continue
            argv = (d / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        args = [a.decode(errors="replace") for a in argv]
        node = next((a.split(":=", 1)[1] for a in args if a.startswith("__node:=")), None)
        if node is None and "-m" in args[:-1] and "--ros-args" in args:  # named by its code
            node = args[args.index("-m") + 1].rsplit(".", 1)[-1]
        ns = next((a.split(":=", 1)[1] for a in args if a.startswith("__ns:=")), "")
        if node is not None:  # not a process between fork and exec, nor a zombie's
            out[int(d.name)] = f"{ns.rstrip('/')}/{node}"
    return out


class Sampler:
    """CPU time (s) and wake-ups of the launcher and its children, sampled every ``period`` s
    in a thread."""

    def __init__(self, pid: int, period: float = 0.2):
        self.pid, self.period = pid, period
        self.roles: dict[int, str] = {pid: "launcher (recorder)"}
        self.latest: dict[int, tuple[float, int]] = {}
        self.stop = threading.Event()
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        while not self.stop.wait(self.period):
            self.sample()

    def sample(self) -> None:
        with self.lock:
            self.roles.update(children(self.pid))
            for pid in self.roles:
                t, w = cpu_s(pid), wakes(pid)
                if t is not None and w is not None:
                    self.latest[pid] = (t, w)

    def snapshot(self) -> dict[int, tuple[float, int]]:
        self.sample()
        with self.lock:
            return dict(self.latest)


def role_group(role: str) -> str:
    """A UAV's node counts as its kind (``planner``), a world's node by its name."""
    parts = role.strip("/").split("/")
    return parts[-1] if len(parts) > 1 else role


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--mode", default="nominal")
    parser.add_argument("--max-time", type=float, default=60.0, help="mission cut to (s)")
    parser.add_argument("--out", type=Path, default=Path("out/fleet-cpu"))
    parser.add_argument("--compose", action="store_true",
                        help="each UAV's estimator and planner in one process (uav-mpc launch)")
    parser.epilog = "Arguments after -- go to uav-mpc launch (--plant jsbsim ...)."
    argv = sys.argv[1:]
    cut_at = argv.index("--") if "--" in argv else len(argv)
    args = parser.parse_args(argv[:cut_at])
    args.launch_args = argv[cut_at + 1:]

    args.out.mkdir(parents=True, exist_ok=True)
    data = yaml.safe_load(args.scenario.read_text())
    data["max_time"] = args.max_time
    cut = args.out / f"{args.scenario.stem}-{args.max_time:g}s.yaml"
    cut.write_text(yaml.safe_dump(data, sort_keys=False))
    launch = [str(Path(sys.executable).with_name("uav-mpc")), "launch", str(cut),
              "--mode", args.mode, "--record", str(args.out / "run"),
              *(["--compose"] if args.compose else []),
              *args.launch_args]
    proc = subprocess.Popen(launch, stdout=subprocess.PIPE, text=True)
    sampler = Sampler(proc.pid)
    first = last = None  # (step, wall s, cpu by pid)
    for line in proc.stdout:
        print(line, end="", flush=True)
        m = PROGRESS.match(line) if first is None else ENDED.match(line)
        if m and int(m.group(2)) > 0:
            mark = (int(m.group(2)), time.monotonic(), sampler.snapshot())
            if first is None:
                first = mark
            else:
                last = mark
    proc.wait()
    sampler.stop.set()
    if first is None or last is None or last[0] <= first[0]:
        raise SystemExit("no complete mission to measure (see the launcher's output above)")
    steps = last[0] - first[0]
    groups: dict[str, list[float]] = {}
    woken: dict[str, float] = {}
    for pid, role in sampler.roles.items():
        if pid in first[2] and pid in last[2]:
            ms = 1e3 * (last[2][pid][0] - first[2][pid][0]) / steps
            groups.setdefault(role_group(role), []).append(ms)
            woken[role_group(role)] = woken.get(role_group(role), 0.0) + (
                last[2][pid][1] - first[2][pid][1]) / steps
    total = sum(sum(v) for v in groups.values())
    wall_ms = 1e3 * (last[1] - first[1]) / steps
    dt = float(data["planner"]["dt"])
    print(f"\nCPU per step over steps {first[0]}-{last[0]} ({steps} steps, load average "
          f"{os.getloadavg()[0]:.1f}):")
    for group, ms in sorted(groups.items(), key=lambda kv: -sum(kv[1])):
        each = f"{sum(ms) / len(ms):6.2f} ms each x {len(ms)}" if len(ms) > 1 else ""
        print(f"  {group:<22} {sum(ms):7.2f} ms  {woken[group]:6.1f} wake-ups  {each}")
    print(f"  {'total':<22} {total:7.2f} ms  {sum(woken.values()):6.1f} wake-ups per step of "
          f"{1e3 * dt:g} ms")
    print(f"wall {wall_ms:.2f} ms per step: real-time factor {1e3 * dt / wall_ms:.2f} "
          f"(2 cores at most {2e3 * dt / total:.2f})")


if __name__ == "__main__":
    main()
