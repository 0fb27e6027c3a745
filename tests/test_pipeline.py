"""The planning step as a pipeline: the plans it makes are pinned, and it takes new parts.

``tests/data/plan-fingerprints.json`` holds, per (mission, mode), a SHA-256 of every plan field
of every step but the wall time (``solve_ms``), byte for byte: the plans of the planner as it
was before its step became a pipeline, kept since. A change that moves any plan by one bit
fails here; one that changes plans on purpose rewrites the file with
``.venv/bin/python tests/test_pipeline.py --write`` and says why in its commit.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from uav_mpc.layouts import draw_layouts
from uav_mpc.planners import MpcPlanner, NominalPlanner, PlannerSetup, make_planner
from uav_mpc.planners.pipeline import ROW_BUILDERS
from uav_mpc.planners.step import RowBlock
from uav_mpc.scenario import load_scenario
from uav_mpc.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
FINGERPRINTS = ROOT / "tests" / "data" / "plan-fingerprints.json"
MODES = ("nominal", "closed_loop", "minmax")


def missions():
    """The pinned missions: a thesis file, a relaxing dense layout, a trap, cut short."""
    dense = draw_layouts(1, 12, "dense")[0]
    return {
        "thesis-5.1": load_scenario(ROOT / "scenarios" / "thesis-5.1.yaml"),
        "dense-s12-000": replace(dense, max_time=30.0),
        "trap-pincer": replace(load_scenario(ROOT / "tests" / "data" / "trap-pincer.yaml"),
                               max_time=30.0),
    }


def fingerprint(scenario, mode: str) -> str:
    """SHA-256 of every plan field but solve_ms, every step (no time budget: no deadline cuts)."""
    planner = make_planner(mode, PlannerSetup.from_scenario(scenario, time_budget=1e6))
    digest = hashlib.sha256()
    plan = planner.plan

    def recorded(*args, **kwargs):
        p = plan(*args, **kwargs)
        for f in dataclasses.fields(p):
            if f.name != "solve_ms":
                value = getattr(p, f.name)
                digest.update(f.name.encode())
                digest.update(np.asarray(value).tobytes() if value is not None else b"None")
        return p

    planner.plan = recorded
    simulate(scenario, planner=planner)
    return digest.hexdigest()


@pytest.mark.parametrize("mode", MODES)
def test_plans_are_bit_identical_to_the_recorded_ones(mode):
    want = json.loads(FINGERPRINTS.read_text())
    for name, s in missions().items():
        assert fingerprint(s, mode) == want[f"{name}/{mode}"], f"{name} {mode}: plans changed"


class _WestOf:
    """A row builder of a test's own: the predicted positions stay west of x = 50 m (hard)."""

    name = "west_of"

    def __init__(self, planner: MpcPlanner):
        self.planner = planner

    def rows(self, step) -> RowBlock:
        p = self.planner
        A = p.Se_pos[:, 0, :]  # p_k,x = x_ref,x + Te e0 + Se v
        b = 50.0 - p.x_ref[0] - p.Te_pos[:, 0, :] @ step.e0
        return RowBlock(A, b)


def test_a_new_constraint_family_is_one_builder_added_to_the_list():
    class Fenced(NominalPlanner):
        row_builders = (*ROW_BUILDERS, _WestOf)

    s = load_scenario(ROOT / "scenarios" / "thesis-5.1.yaml")
    setup = PlannerSetup.from_scenario(s, target=np.array([400.0, 0.0]))
    x = np.array([0.0, 0.0, 20.0, 0.0, 0.0, 0.0])
    free, fenced = NominalPlanner(setup).plan(x, []), Fenced(setup).plan(x, [])
    assert free.path[:, 0].max() > 50.0  # the target pulls it east ...
    assert fenced.status == "optimal" and fenced.path[:, 0].max() <= 50.0 + 1e-6  # ... not past


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    prints = {f"{name}/{mode}": fingerprint(s, mode)
              for name, s in missions().items() for mode in MODES}
    FINGERPRINTS.write_text(json.dumps(prints, indent=1) + "\n")
