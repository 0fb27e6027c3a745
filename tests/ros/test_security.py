"""SROS2 where it exists: ``uav-mpc launch --secure`` refuses where it cannot be had.

The ros-jazzy-* wheels' Fast DDS has no DDS Security plugins: --secure must refuse, before
anything starts, rather than run unprotected; the docker image (not buildable here) has them.
"""

from uav_mpc_bringup import security

from .conftest import SCENARIOS, Launch, descendants


def complete_keystore(root):
    for name in security.ENCLAVES:
        d = root / "enclaves" / "uav_mpc" / name
        d.mkdir(parents=True)
        for f in security.ENCLAVE_FILES:
            (d / f).write_text("placeholder\n")
    return root


def test_the_wheels_fast_dds_has_no_security_plugins_and_a_library_with_them_is_recognised(
    tmp_path,
):
    libs = security.fastdds_libraries()
    assert libs and not any(security.has_security_plugins(p) for p in libs)
    lib = tmp_path / "libfastrtps.so.2.14"
    lib.write_bytes(
        b"\0" * (1 << 20) + b"builtin.PKI-DH" + b"\0" * 100
    )  # the name across a chunk boundary
    assert security.has_security_plugins(lib)


def test_launch_secure_refuses_without_security_plugins_before_anything_starts(tmp_path):
    keystore = complete_keystore(tmp_path / "keystore")
    out = tmp_path / "out"
    run = Launch(
        str(SCENARIOS / "head-on-30.yaml"), "--record", str(out), "--secure", str(keystore)
    )
    assert run.wait(60) == 2
    assert (
        "--secure: this ROS 2 middleware has no DDS Security plugins (no builtin.PKI-DH"
        in run.output
    )
    assert "refusing to run unprotected" in run.output
    assert not out.exists() and not descendants(run.popen.pid)


def test_an_incomplete_keystore_is_named_file_by_file(tmp_path):
    keystore = complete_keystore(tmp_path / "keystore")
    (keystore / "enclaves" / "uav_mpc" / "planner" / "permissions.p7s").unlink()
    try:
        security.check_keystore(keystore)
    except security.SecurityUnavailable as exc:
        assert str(keystore / "enclaves" / "uav_mpc" / "planner" / "permissions.p7s") in str(exc)
    else:
        raise AssertionError("an incomplete keystore was accepted")
