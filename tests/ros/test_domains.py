"""The ROS tests' domain ids (tests/ros/domains.py): never shared, never reused, nothing left on.

Real processes and real sockets: another process holding an id's lock, a process started with an
id in its environment, a UDP socket bound in an id's Fast DDS port range.
"""

import os
import socket
import subprocess
import sys

import pytest

from uav_mpc_ros.stack import DOMAIN_GAIN, PORT_BASE, domain_id

from . import domains
from .domains import LeakedProcessWarning, held_domain

PARTICIPANT = ("import rclpy, time; rclpy.init(); node = rclpy.create_node('other_stack'); "
               "print('up', flush=True); time.sleep(60)")
HOLD = ("import fcntl, sys, time; f = open(sys.argv[1], 'w'); fcntl.flock(f, fcntl.LOCK_EX); "
        "print('held', flush=True); time.sleep(60)")


def test_ids_held_one_after_another_are_all_different():
    seen = []
    for _ in range(5):
        with held_domain() as d:
            seen.append(d)
    assert len(set(seen)) == 5


def test_an_id_locked_by_another_process_is_skipped(monkeypatch):
    monkeypatch.setattr(domains, "_candidates", lambda: [201, 202])
    domains.LOCK_DIR.mkdir(exist_ok=True)
    other = subprocess.Popen([sys.executable, "-c", HOLD, str(domains.LOCK_DIR / "201.lock")],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert other.stdout.readline().strip() == "held"
        with held_domain() as d:
            assert d == 202
    finally:
        other.kill()
        other.wait()


def test_an_id_with_a_participant_socket_or_a_process_on_it_is_skipped(monkeypatch):
    monkeypatch.setattr(domains, "_candidates", lambda: [203, 204, 205])
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", PORT_BASE + DOMAIN_GAIN * 203 + 10))  # a participant's port
        sleeper = subprocess.Popen(["sleep", "60"], env={"ROS_DOMAIN_ID": "204"})
        try:
            with held_domain() as d:
                assert d == 205
        finally:
            sleeper.kill()
            sleeper.wait()


def test_a_process_left_on_the_domain_is_killed_and_reported(monkeypatch):
    monkeypatch.setattr(domains, "_candidates", lambda: [206])
    with pytest.warns(LeakedProcessWarning, match="sleep 60"):
        with held_domain() as d:
            leaked = subprocess.Popen(["sleep", "60"], env={"ROS_DOMAIN_ID": str(d)},
                                      start_new_session=True)
            monkeypatch.setattr(domains, "LEAK_GRACE_S", 0.5)
    assert leaked.wait(timeout=5) == -9


def test_a_launcher_picks_a_domain_no_other_stack_is_on(monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    with held_domain() as d:
        assert domain_id(first=d) == str(d)
        env = {**os.environ, "ROS_DOMAIN_ID": str(d), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        other = subprocess.Popen([sys.executable, "-c", PARTICIPANT], env=env,
                                 stdout=subprocess.PIPE, text=True)
        try:
            assert other.stdout.readline().strip() == "up"
            assert domain_id(first=d) != str(d)
        finally:
            other.kill()
            other.wait()


def test_a_launcher_keeps_the_domain_its_environment_names(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert domain_id() == "42"
