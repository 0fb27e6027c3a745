"""The scenarios shipped with uav_mpc (package data).

The CLI, the nodes and the launch files find them one way: :func:`scenario_file`.

The YAML files live in this folder (``src/uav_mpc/scenarios/``); the repository's top-level
``scenarios`` is a link to it, so ``scenarios/thesis-7.1.yaml`` works from a checkout.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

#: The scenario a command or node flies when given none.
DEFAULT = "thesis-7.1"


def scenario_dir() -> Path:
    """Folder of the shipped scenario files."""
    return Path(str(files(__name__)))


def scenario_file(name: str = DEFAULT) -> Path:
    """Path of the shipped scenario ``name`` (file stem, e.g. ``thesis-7.1``).

    Raises
    ------
    FileNotFoundError
        If no such scenario ships with uav_mpc (the message lists those that do).
    """
    path = scenario_dir() / f"{name}.yaml"
    if not path.is_file():
        shipped = ", ".join(sorted(p.stem for p in scenario_dir().glob("*.yaml")))
        raise FileNotFoundError(f"no shipped scenario {name!r} (shipped: {shipped})")
    return path
