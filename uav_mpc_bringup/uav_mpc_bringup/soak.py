"""Load and soak: real-time missions through the ROS stack under attack and faults.

Each mission: a random layout (uav_mpc.layouts), ``uav-mpc launch LAYOUT --realtime`` as a
child process, one intruder flooding the domain (``python -m uav_mpc_bringup.intruder``, the
attack cycling through uav_mpc_ros.stack.ATTACKS: commands, enemies, status, fixes and junk),
and one SIGKILL of the planner or the estimator at a random moment, which the launcher
restarts. While it flies the soak samples every process the launcher started (its pid is in
their environment, uav_mpc_ros.stack.LAUNCHER_PID_ENV) for resident memory and the Fast DDS
shared-memory segments they map; afterwards it checks that no process of it is left and counts
those segments still in /dev/shm (a SIGKILLed process cannot remove its own). Rows go to
``soak.json``; the totals are printed.

No rclpy here: the stack and the intruder are other processes.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from uav_mpc.layouts import draw_layouts, write_layouts
from uav_mpc_ros.stack import ATTACKS, LAUNCHER_PID_ENV, domain_id

from . import intruder

INTRUDER_MODULE = intruder.__name__
INTRUDER_RATE_HZ = 2000.0
SAMPLE_PERIOD_S = 0.25
KILLABLE = ("planner", "estimator")
LAUNCH_GRACE_S = 120.0  # beyond the mission's own max_time
SHM = Path("/dev/shm")


@dataclass
class MissionResult:
    """One soak mission. Memory in MB, times in s."""

    scenario: str
    attack: str
    killed: str
    exit_code: int
    reached_target: bool | None
    end_reason: str
    steps: int
    held_steps: int  # steps flown on the simulator's safe command (no command in time)
    late_commands: int  # commands refused because their step had been flown
    rejected_commands: int
    intruder_rate_hz: float
    wall_s: float
    peak_rss_mb: dict[str, float] = field(default_factory=dict)
    leaked_processes: int = 0
    shm_left: int = 0  # segments the mission's processes mapped, still in /dev/shm after it


def processes_with(entry: str) -> dict[int, str]:
    """Live processes whose environment holds ``entry`` (``NAME=value``): pid -> command line."""
    marker = entry.encode()
    found = {}
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if marker not in (proc / "environ").read_bytes().split(b"\0"):
                continue
            if (proc / "stat").read_text().rsplit(")", 1)[1].split()[0] == "Z":
                continue
            found[int(proc.name)] = (proc / "cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
    return found


def processes_of(launcher_pid: int) -> dict[int, str]:
    """Live processes started by the launcher ``launcher_pid``: pid -> node name ("?" if none)."""
    found = {}
    for pid, cmd in processes_with(f"{LAUNCHER_PID_ENV}={launcher_pid}").items():
        m = re.search(r"__node:=(\w+)", cmd)
        found[pid] = m.group(1) if m else "starting"  # not yet exec'd into the node
    return found


def rss_mb(pid: int) -> float:
    """Resident memory of process ``pid`` in MB (0 if it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def shm_segments(pid: int) -> set[str]:
    """The Fast DDS shared-memory segments (not the per-domain port queues) a process maps."""
    try:
        lines = Path(f"/proc/{pid}/maps").read_text().splitlines()
    except OSError:
        return set()
    return {
        line.split()[-1] for line in lines if f"{SHM}/fastrtps_" in line and "_port" not in line
    }


def scenarios(seed: int, count: int, folder: Path) -> list[Path]:
    """``count`` scenario files for the missions: random moderate layouts, in ``folder``."""
    return write_layouts(draw_layouts(count, seed, "moderate"), folder)


def capped(path: Path, max_time: float | None, folder: Path) -> Path:
    """The scenario file with max_time at most ``max_time`` s (a copy in ``folder``)."""
    if max_time is None:
        return path
    import yaml

    data = yaml.safe_load(path.read_text())
    data["max_time"] = min(float(data["max_time"]), max_time)
    out = folder / f"{path.stem}-capped.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def fly(
    scenario: Path, out: Path, attack: str, rng: np.random.Generator, env: dict
) -> MissionResult:
    """One soak mission (module docstring)."""
    import yaml

    s = yaml.safe_load(scenario.read_text())
    max_time = float(s["max_time"])
    segments: set[str] = set()
    started = time.monotonic()
    launch = _start(["uav_mpc.cli", "launch", str(scenario), "--realtime", "--record", str(out)],
                    env, subprocess.STDOUT)
    lines: list[str] = []
    output = launch.stdout
    assert output is not None  # started with stdout=PIPE
    reader = threading.Thread(
        target=lambda: lines.extend(line.rstrip("\n") for line in output), daemon=True
    )
    reader.start()
    intruder = _start([INTRUDER_MODULE, attack, "--scenario", str(scenario),
                       "--rate", str(INTRUDER_RATE_HZ)], env, subprocess.DEVNULL)
    victim = str(rng.choice(KILLABLE))
    kill_at = started + float(rng.uniform(5.0, 5.0 + max(1.0, 0.5 * max_time)))
    killed = ""
    peak: dict[str, float] = {}
    try:
        while launch.poll() is None and time.monotonic() - started < max_time + LAUNCH_GRACE_S:
            procs = processes_of(launch.pid)
            for pid, name in procs.items():
                if name != "starting":
                    peak[name] = max(peak.get(name, 0.0), rss_mb(pid))
                segments |= shm_segments(pid)
            peak["launcher"] = max(peak.get("launcher", 0.0), rss_mb(launch.pid))
            if not killed and time.monotonic() > kill_at:
                pids = [pid for pid, name in procs.items() if name == victim]
                if pids and any(" t = " in line for line in lines):  # the mission is flying
                    os.kill(pids[0], signal.SIGKILL)
                    killed = victim
            time.sleep(SAMPLE_PERIOD_S)
    finally:
        if launch.poll() is None:
            launch.send_signal(signal.SIGINT)
        code = _wait(launch)
        intruder.send_signal(signal.SIGINT)
        _wait(intruder)
        reader.join(timeout=5)
    rate = 0.0
    try:
        report = intruder.stdout.read() if intruder.stdout else ""
        rate = json.loads(report.strip().splitlines()[-1])["rate_hz"]
    except (ValueError, IndexError, KeyError):
        pass
    time.sleep(0.5)  # the launcher reaped its nodes before exiting; let /proc settle
    leaked = processes_of(launch.pid)
    for pid in leaked:
        os.kill(pid, signal.SIGKILL)
    summary = _read_json(out / "summary.json")
    held = _count_status(out / "trajectory.csv", "held")
    reasons = summary.get("rejected_command_reasons", {})
    return MissionResult(
        scenario=s.get("name", scenario.stem),
        attack=attack,
        killed=killed,
        exit_code=code,
        reached_target=summary.get("reached_target"),
        end_reason=summary.get("end_reason", ""),
        steps=summary.get("steps", 0),
        held_steps=held,
        late_commands=int(reasons.get("for a past step", 0)),
        rejected_commands=int(summary.get("rejected_commands", 0)),
        intruder_rate_hz=rate,
        wall_s=round(time.monotonic() - started, 1),
        peak_rss_mb={k: round(v, 1) for k, v in sorted(peak.items())},
        leaked_processes=len(leaked),
        shm_left=sum(Path(s).exists() for s in segments),
    )


def _start(module_args: list[str], env: dict, stderr) -> subprocess.Popen:
    """``python -m MODULE ARGS`` in its own session, its output readable as text."""
    return subprocess.Popen([sys.executable, "-m", *module_args], env=env, stdout=subprocess.PIPE,
                            stderr=stderr, text=True, start_new_session=True)


def _wait(p: subprocess.Popen) -> int:
    for sig in (None, signal.SIGTERM, signal.SIGKILL):
        if sig is not None:
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                pass
        try:
            return p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            continue
    return p.wait()


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def _count_status(path: Path, status: str) -> int:
    try:
        import csv

        with path.open() as fh:
            return sum(r["status"] == status for r in csv.DictReader(fh))
    except (OSError, KeyError):
        return 0


def soak(minutes: float, out: Path, seed: int = 0, mission_time: float | None = None) -> dict:
    """Fly missions for ``minutes`` of wall time; write out/soak.json and return its content."""
    out = Path(out)
    (out / "layouts").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    env = {
        **os.environ,
        "ROS_DOMAIN_ID": domain_id(),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "PYTHONUNBUFFERED": "1",
        "ROS_LOG_DIR": os.environ.get("ROS_LOG_DIR") or str(out / "ros_log"),
    }
    deadline = time.monotonic() + 60.0 * minutes
    files = scenarios(seed, max(1, int(minutes * 4) + 1), out / "layouts")
    results: list[MissionResult] = []
    while time.monotonic() < deadline:
        i = len(results)
        path = capped(files[i % len(files)], mission_time, out / "layouts")
        r = fly(path, out / f"mission-{i:03d}", ATTACKS[i % len(ATTACKS)], rng, env)
        results.append(r)
        print(
            f"mission {i}: {r.scenario}, attack {r.attack} at {r.intruder_rate_hz:g}/s, "
            f"killed {r.killed or '-'}: exit {r.exit_code}, {r.end_reason}, {r.steps} steps, "
            f"{r.held_steps} held, "
            f"{r.rejected_commands} commands rejected, peak RSS {r.peak_rss_mb} MB, "
            f"{r.leaked_processes} processes left, {r.shm_left} shm segments left",
            flush=True,
        )
    report = {
        "minutes": minutes,
        "missions": len(results),
        "completed": sum(r.exit_code == 0 for r in results),
        "reached_target": sum(bool(r.reached_target) for r in results),
        "late_commands": sum(r.late_commands for r in results),
        "held_steps": sum(r.held_steps for r in results),
        "rejected_commands": sum(r.rejected_commands for r in results),
        "peak_rss_mb": {
            n: max(r.peak_rss_mb.get(n, 0.0) for r in results)
            for n in sorted({n for r in results for n in r.peak_rss_mb})
        },
        "leaked_processes": sum(r.leaked_processes for r in results),
        "shm_left": sum(r.shm_left for r in results),
        "runs": [asdict(r) for r in results],
    }
    (out / "soak.json").write_text(json.dumps(report, indent=2) + "\n")
    return report
