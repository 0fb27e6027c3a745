"""Parameter files and the planner: a full dump, a run-time file (README: parameter files).

A planner runs alone (``-p scenario:=`` thesis-7.1, no simulator) in the test's domain, through
its installed executable. Its dump (every parameter, as ``ros2 param dump`` writes it) loaded
back into it by rclpy's parameter client (what ``ros2 param load`` calls) has exactly the
read-only parameters refused, rclpy's own start_type_description_service among them; given at
start with ``--params-file``, a new planner takes every value of it without a warning; the
shipped run-time file (planner_pkg config/planner.yaml) loads with every parameter set.
"""

import signal
import subprocess

import yaml
from rclpy.parameter import parameter_dict_from_yaml_file, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from uav_mpc_bringup.launcher import executable
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS

SCENARIO = SCENARIOS / "thesis-7.1.yaml"
TIMEOUT_S = 60.0


class Planner:
    """The installed planner_node with ``args``, its output in ``log``, and a parameter client."""

    def __init__(self, probe, log, *args: str):
        with open(log, "wb") as out:
            self.popen = subprocess.Popen(
                [str(executable("planner_pkg", "planner_node")), "--ros-args",
                 "-p", f"scenario:={SCENARIO}", *args],
                stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        self.probe, self.log = probe, log
        self.client = AsyncParameterClient(probe.node, "planner")
        probe.spin_until(lambda: self.client.wait_for_services(timeout_sec=0.1), TIMEOUT_S,
                         f"the planner's parameter services\n{log.read_text()}")

    def answer(self, future, what: str):
        return self.probe.spin_until(lambda: future.done() and future.result(), TIMEOUT_S, what)

    def values(self) -> dict:
        names = self.answer(self.client.list_parameters(), "the parameter names").result.names
        got = self.answer(self.client.get_parameters(names), "the values").values
        return dict(zip(names, map(parameter_value_to_python, got)))

    def load(self, path) -> dict[str, str]:
        """``ros2 param load /planner PATH``: name -> reason of each parameter refused."""
        results = self.answer(self.client.load_parameter_file(str(path)), "the load").results
        sent = list(parameter_dict_from_yaml_file(str(path)))  # in the order load sends them
        assert len(results) == len(sent)
        return {n: r.reason for n, r in zip(sent, results) if not r.successful}

    def stop(self) -> str:
        self.popen.send_signal(signal.SIGINT)
        assert self.popen.wait(30) == 0, self.log.read_text()
        return self.log.read_text()


def test_a_dump_loads_back_but_for_read_only_ones_and_starts_a_planner_cleanly(probe, tmp_path):
    first = Planner(probe, tmp_path / "first.log", "-p", "mode:=minmax", "-p", "horizon:=7")
    try:
        values = first.values()
        dump = tmp_path / "planner-dump.yaml"
        dump.write_text(yaml.safe_dump({"/planner": {"ros__parameters": values}}))
        refused = first.load(dump)
    finally:
        first.stop()
    assert {"start_type_description_service", "scenario", "max_platforms"} <= set(refused)
    assert all("read-only" in reason for reason in refused.values()), refused
    assert {"mode", "horizon", "q", "r", "deflection_deg", "use_sim_time"}.isdisjoint(refused)

    second = Planner(probe, tmp_path / "second.log", "--params-file", str(dump))
    try:
        started = second.values()
    finally:
        log = second.stop()
    assert started == values and started["mode"] == "minmax" and started["horizon"] == 7
    assert "read-only" not in log and "WARN" not in log and "rror" not in log, log


def test_the_shipped_run_time_file_loads_with_every_parameter_set(probe, tmp_path):
    path = ifc.package_share("planner_pkg") / "config" / "planner.yaml"
    planner = Planner(probe, tmp_path / "planner.log")
    try:
        assert planner.load(path) == {}
        assert planner.values()["mode"] == "minmax"
    finally:
        planner.stop()
