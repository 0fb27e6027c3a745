"""The lint gate, as ros2's own packages run flake8 and pep257 from their tests.

ruff checks the whole repository with the configuration in pyproject.toml: pycodestyle (lines
<= 99), pyflakes, warnings, import order, and numpy-convention docstrings for every public
class and function of the core library. mypy checks the core library's types with the
configuration in pyproject.toml (what ``make lint`` runs).
"""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    run = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(REPO)],
                         capture_output=True, text=True, cwd=REPO)
    assert run.returncode == 0, run.stdout + run.stderr


def test_mypy_finds_nothing_in_the_core_library():
    run = subprocess.run([sys.executable, "-m", "mypy"],
                         capture_output=True, text=True, cwd=REPO)
    assert run.returncode == 0, run.stdout + run.stderr
