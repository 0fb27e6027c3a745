"""Every test ``make test-fast`` leaves out as long (tests/conftest.py: LONG) still exists."""

from pathlib import Path

import pytest
from conftest import LONG

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("nodeid", LONG)
def test_each_long_test_names_a_test_function(nodeid):
    path, name = nodeid.split("::")
    assert f"def {name}(" in (REPO / path).read_text(), nodeid
