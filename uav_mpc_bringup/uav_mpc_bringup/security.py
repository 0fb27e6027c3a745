"""SROS2 for ``uav-mpc launch --secure KEYSTORE``: check middleware and keystore, then enclaves.

With DDS Security every participant proves its identity with a certificate of the keystore's
identity CA and may publish and subscribe only what its enclave's signed permissions grant
(``docker/sros2_policy.xml``: only /uav_mpc/planner may write /uav/accel_cmd, only /uav_mpc/sim
/mission/status, ...), and the traffic is encrypted. The launcher runs every node in its
enclave (``--ros-args --enclave /uav_mpc/<node>``) and itself (the recorder) in
/uav_mpc/recorder, with ``ROS_SECURITY_ENABLE=true`` and ``ROS_SECURITY_STRATEGY=Enforce`` (a
participant without valid security files does not start, instead of starting unprotected).

That needs the Fast DDS security plugins (``builtin.PKI-DH``, ``builtin.Access-Permissions``,
``builtin.AES-GCM-GMAC``), which the ``ros-jazzy-*`` wheels' libfastrtps is built without: on
them ``--secure`` refuses to start (:class:`SecurityUnavailable`) rather than run unprotected.
The ``ros:jazzy`` image has them (docker/: the keystore is made with ``ros2 security
generate_artifacts``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ENCLAVE_ROOT = "/uav_mpc"
#: Enclave names: the four nodes and the launcher's recorder.
ENCLAVES = ("sim", "enemy", "estimator", "planner", "recorder")
#: Files ``ros2 security create_enclave`` writes into each enclave directory.
ENCLAVE_FILES = (
    "cert.pem",
    "key.pem",
    "identity_ca.cert.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
)
PKI_PLUGIN = b"builtin.PKI-DH"


class SecurityUnavailable(FileNotFoundError):
    """--secure cannot be honoured: no security plugins, or an incomplete keystore."""


def enclave(name: str) -> str:
    return f"{ENCLAVE_ROOT}/{name}"


def fastdds_libraries() -> list[Path]:
    """The libfastrtps / libfastdds files this ROS would load (its library path, the venv)."""
    dirs = [Path(d) for d in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep) if d]
    dirs.append(Path(sys.prefix) / "lib")
    found: dict[int, Path] = {}  # by size: the wheels ship the same library under three names
    for d in dirs:
        for pattern in ("libfastrtps.so*", "libfastdds.so*"):
            for p in sorted(d.glob(pattern)):
                if p.is_file() and not p.is_symlink():
                    found.setdefault(p.stat().st_size, p)
    return list(found.values())


def has_security_plugins(library: Path) -> bool:
    """Whether a Fast DDS library has the DDS Security plugins (names ``builtin.PKI-DH``)."""
    tail = b""
    with open(library, "rb") as fh:
        while chunk := fh.read(1 << 20):
            if PKI_PLUGIN in tail + chunk:
                return True
            tail = chunk[-len(PKI_PLUGIN) :]
    return False


def check_middleware() -> None:
    """Raise SecurityUnavailable unless this ROS's Fast DDS has the security plugins."""
    libs = fastdds_libraries()
    if not libs:
        raise SecurityUnavailable(
            "--secure: no Fast DDS library found on LD_LIBRARY_PATH or in "
            f"{Path(sys.prefix) / 'lib'}; SROS2 cannot be checked, refusing to run"
        )
    if not any(has_security_plugins(p) for p in libs):
        raise SecurityUnavailable(
            f"--secure: this ROS 2 middleware has no DDS Security plugins "
            f"(no {PKI_PLUGIN.decode()} in {', '.join(map(str, libs))}): the ros-jazzy-* "
            "wheels' Fast DDS is built without them. Run the secure stack on a ROS 2 install "
            "built with security, e.g. the ros:jazzy image "
            "(docker/README.md); refusing to run unprotected"
        )


def check_keystore(keystore: Path) -> None:
    """Raise SecurityUnavailable naming every enclave file missing from ``keystore``."""
    missing = [
        str(keystore / "enclaves" / ENCLAVE_ROOT.strip("/") / n / f)
        for n in ENCLAVES
        for f in ENCLAVE_FILES
        if not (keystore / "enclaves" / ENCLAVE_ROOT.strip("/") / n / f).is_file()
    ]
    if missing:
        raise SecurityUnavailable(
            f"--secure {keystore}: keystore incomplete, missing {', '.join(missing[:6])}"
            + (f" and {len(missing) - 6} more" if len(missing) > 6 else "")
            + " (docker/sros2.sh makes it)"
        )


def secure_environment(keystore: Path) -> dict[str, str]:
    """Environment of a secured stack: the keystore, security on, Enforce."""
    return {
        "ROS_SECURITY_KEYSTORE": str(keystore.resolve()),
        "ROS_SECURITY_ENABLE": "true",
        "ROS_SECURITY_STRATEGY": "Enforce",
    }


def prepare(keystore: str | Path) -> dict[str, str]:
    """Check middleware and keystore; the stack's environment (raises SecurityUnavailable)."""
    check_middleware()
    path = Path(keystore)
    check_keystore(path)
    return secure_environment(path)
