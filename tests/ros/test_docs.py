"""The documentation site builds with no warning, its generated pages from the code of now.

`make docs` runs the same build: Sphinx with warnings as errors, every tutorial executed (a
tutorial whose command fails fails the build), the parameter tables asked of the started nodes.
"""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def build(out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sphinx", "-E", "-W", "--keep-going", "-q",
                           "-b", "html", "-d", str(out / "doctrees"), str(REPO / "docs"),
                           str(out / "html")], capture_output=True, text=True, cwd=REPO)


def test_the_site_builds_with_no_warning_and_every_reference_page_is_there(ros_env, tmp_path):
    run = build(tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "WARNING" not in run.stderr, run.stderr
    html = tmp_path / "html"
    for page in ("index", "getting-started", "reference/cli", "reference/ros-interfaces",
                 "reference/messages", "reference/scenario", "reference/api", "performance",
                 "changelog"):
        assert (html / f"{page}.html").is_file(), page
