"""The stack's Fast DDS profile: loaded by every stack process unless the user names another.

Its effect (a lost reliable sample repaired within the sample period under a flood) is what
test_hostile's flood test measures; here, that the profile is installed, well formed, kept by a
restarted node's profile, and that a user's own profile wins.
"""

import os
import xml.etree.ElementTree as ET

from sim_pkg import sim_node
from uav_mpc_bringup.launcher import RESTART_PARTICIPANT_ID, restart_profile
from uav_mpc_ros import interfaces as ifc

NS = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
HEARTBEAT = "p:data_writer/p:times/p:heartbeatPeriod/p:nanosec"


def test_the_installed_profile_sets_a_heartbeat_well_within_a_sample_period():
    root = ET.parse(ifc.dds_profile()).getroot()
    assert int(root.find(HEARTBEAT, NS).text) * 1e-9 <= 0.1
    assert root.find("p:data_writer", NS).get("is_default_profile") == "true"


def test_a_restarted_nodes_profile_keeps_the_heartbeat_and_gets_its_own_participant_id():
    root = ET.fromstring(restart_profile(RESTART_PARTICIPANT_ID))
    stack = ET.parse(ifc.dds_profile()).getroot()
    assert root.find(HEARTBEAT, NS).text == stack.find(HEARTBEAT, NS).text
    assert root.find("p:participant/p:rtps/p:participantID", NS).text == str(
        RESTART_PARTICIPANT_ID
    )


def test_the_profile_is_set_for_the_process_unless_the_user_named_one(monkeypatch, tmp_path):
    monkeypatch.delenv(ifc.DDS_PROFILE_ENV, raising=False)
    ifc.use_dds_profile()
    assert os.environ[ifc.DDS_PROFILE_ENV] == str(ifc.dds_profile())
    own = tmp_path / "mine.xml"
    monkeypatch.setenv(ifc.DDS_PROFILE_ENV, str(own))
    ifc.use_dds_profile()
    assert os.environ[ifc.DDS_PROFILE_ENV] == str(own)


def _heartbeat_s(root) -> float:
    sec = int(root.find(HEARTBEAT.replace("nanosec", "sec"), NS).text)
    return sec + int(root.find(HEARTBEAT, NS).text) * 1e-9


def test_a_lockstep_stack_announces_its_samples_less_often_within_the_step_timeout():
    installed = ET.parse(ifc.dds_profile()).getroot()
    lockstep = ET.fromstring(ifc.dds_profile_text(lockstep=True))
    assert _heartbeat_s(lockstep) == ifc.LOCKSTEP_HEARTBEAT_S > _heartbeat_s(installed)
    step_timeout = next(p.default for p in sim_node.PARAMETERS if p.name == "step_timeout")
    assert ifc.LOCKSTEP_HEARTBEAT_S < step_timeout  # a lost sample is repaired before it
    assert ET.tostring(lockstep.find("p:data_reader", NS)) == ET.tostring(
        installed.find("p:data_reader", NS))
    restarted = ET.fromstring(restart_profile(RESTART_PARTICIPANT_ID, lockstep=True))
    assert _heartbeat_s(restarted) == ifc.LOCKSTEP_HEARTBEAT_S


def test_a_lockstep_stack_gets_its_profile_real_time_the_installed_one_and_the_user_theirs(
        monkeypatch, tmp_path):
    monkeypatch.delenv(ifc.DDS_PROFILE_ENV, raising=False)
    env = ifc.stack_profile_env(tmp_path, realtime=False)
    written = ET.parse(env[ifc.DDS_PROFILE_ENV]).getroot()
    assert _heartbeat_s(written) == ifc.LOCKSTEP_HEARTBEAT_S
    monkeypatch.setenv(ifc.DDS_PROFILE_ENV, env[ifc.DDS_PROFILE_ENV])  # a lockstep run before
    installed = {ifc.DDS_PROFILE_ENV: str(ifc.dds_profile())}
    assert ifc.stack_profile_env(tmp_path, realtime=True) == installed
    own = tmp_path / "mine.xml"
    monkeypatch.setenv(ifc.DDS_PROFILE_ENV, str(own))
    assert ifc.stack_profile_env(tmp_path, realtime=False) == {}
