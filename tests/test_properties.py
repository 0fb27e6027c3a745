"""Property tests (hypothesis): the enemy half-planes and the scenario loader on generated inputs.

- Every half-plane the constraint builder generates, deflected or not, excludes its whole
  circle and keeps the UAV's current position feasible when the UAV is outside the circle.
- The scenario loader never raises anything but ScenarioError, and a rejection of a document
  in which one field was replaced names that field.
"""

import copy
import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from test_scenario_validation import BASE, edited, parent

from uav_mpc.constraints import EnemyConstraintBuilder, tangent_halfplane
from uav_mpc.scenario import Scenario, ScenarioError, load_scenario, parse_scenario

#: No timing assertions in tests: hypothesis would fail an example that is slow on a busy machine.
NO_DEADLINE = settings(deadline=None)

# --- the constraint builder ------------------------------------------------------------------

coord = st.floats(-1e5, 1e5, allow_nan=False)
point = st.tuples(coord, coord).map(np.array)
radius = st.floats(1.0, 5e3)
velocity = st.tuples(st.floats(-80, 80), st.floats(-80, 80)).map(np.array)
angle = st.floats(0.0, 89.9).map(np.deg2rad)


def tol(*scales) -> float:
    """Round-off allowance (m) for coordinates of the given magnitudes."""
    return 1e-9 * max(1.0, *(float(np.max(np.abs(s))) for s in scales))


def outside(centre, r, direction, gap):
    """A UAV position ``gap`` metres outside the circle, in ``direction`` (rad) from the centre."""
    return centre + (r + gap) * np.array([np.cos(direction), np.sin(direction)])


def assert_excludes_circle(h, centre, r):
    """min over the disc of normal . p is normal . centre - r: not inside the half-plane."""
    assert math.isclose(float(np.hypot(*h.normal)), 1.0, rel_tol=1e-12)
    assert float(h.normal @ centre) - r >= h.offset - tol(centre, r)
    rim = centre + r * np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 64)])
    assert np.all(rim @ h.normal >= h.offset - tol(centre, r))


@NO_DEADLINE
@given(centre=point, r=radius, direction=st.floats(-np.pi, np.pi), gap=st.floats(0.0, 1e4),
       deflection=st.floats(-np.pi / 2, np.pi / 2))
def test_a_tangent_halfplane_excludes_its_circle_for_any_geometry_and_rotation(
    centre, r, direction, gap, deflection
):
    uav = outside(centre, r, direction, gap)
    h = tangent_halfplane(uav, centre, r, deflection)
    assert_excludes_circle(h, centre, r)
    if deflection == 0.0:
        assert h.contains(uav, tol(uav, centre, r))


@NO_DEADLINE
@given(centre=point, r=radius, uav=point)
def test_the_undeflected_halfplane_keeps_any_uav_outside_the_circle_feasible(centre, r, uav):
    h = tangent_halfplane(uav, centre, r)
    assert_excludes_circle(h, centre, r)
    if np.linalg.norm(uav - centre) >= r + tol(uav, centre, r):
        assert h.contains(uav, tol(uav, centre, r))


@NO_DEADLINE
@given(
    centre=point,
    r=radius,
    steps=st.lists(
        st.tuples(st.floats(-np.pi, np.pi), st.floats(0.0, 3e3), velocity), min_size=1, max_size=6
    ),
    deflection=angle,
    trigger=st.floats(1.0, 180.0).map(np.deg2rad),
)
def test_the_builder_keeps_both_properties_with_deflection_and_sticky_sides(
    centre, r, steps, deflection, trigger
):
    builder = EnemyConstraintBuilder(deflection, trigger)
    for (
        direction,
        gap,
        v,
    ) in steps:  # one platform seen on successive steps: its side is remembered
        uav = outside(centre, r, direction, gap)
        h = builder.build(uav, v, "sam", centre, r)
        assert_excludes_circle(h, centre, r)
        assert h.contains(uav, tol(uav, centre, r))


@NO_DEADLINE
@given(centre=point, r=radius, direction=st.floats(-np.pi, np.pi), gap=st.floats(0.0, 3e3),
       off_axis=st.floats(-20.0, 20.0).map(np.deg2rad), speed=st.floats(1.0, 80.0),
       deflection=st.floats(1.0, 60.0).map(np.deg2rad))
def test_head_on_approaches_are_deflected_and_stay_feasible(
    centre, r, direction, gap, off_axis, speed, deflection
):
    """Flying nearly straight at the platform (within the 22.5 deg trigger) rotates the tangent
    point by the deflection angle whenever the UAV's position stays feasible, else not at all."""
    uav = outside(centre, r, direction, gap)
    heading = direction + np.pi + off_axis  # towards the centre, off by off_axis
    v = speed * np.array([np.cos(heading), np.sin(heading)])
    builder = EnemyConstraintBuilder(deflection, np.deg2rad(22.5))
    h = builder.build(uav, v, "sam", centre, r)
    assert_excludes_circle(h, centre, r)
    assert h.contains(uav, tol(uav, centre, r))
    side = builder.sides["sam"]
    rotated = -np.array(
        [np.cos(direction + side * deflection), np.sin(direction + side * deflection)]
    )
    # the rotated half-plane keeps the UAV iff (r + gap) cos(deflection) >= r
    if (r + gap) * np.cos(deflection) > r + 1e-6 * r + tol(uav, centre, r):
        np.testing.assert_allclose(h.normal, rotated, atol=1e-9)
    elif (r + gap) * np.cos(deflection) < r - 1e-6 * r:
        np.testing.assert_allclose(
            h.normal, -np.array([np.cos(direction), np.sin(direction)]), atol=1e-9
        )


# --- the scenario loader ---------------------------------------------------------------------

yaml_scalars = (st.none() | st.booleans() | st.integers() | st.integers(-10**400, 10**400)
                | st.floats() | st.text(max_size=12))
yaml_values = st.recursive(
    yaml_scalars,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.text(max_size=8) | st.integers(), inner, max_size=4)
    ),
    max_leaves=12,
)


def field_paths(node, prefix=()):
    """Every path (tuple of keys and indices) to a value of the document, containers included."""
    items = (
        node.items()
        if isinstance(node, dict)
        else enumerate(node)
        if isinstance(node, list)
        else ()
    )
    for k, v in items:
        yield prefix + (k,)
        yield from field_paths(v, prefix + (k,))


PATHS = list(field_paths(BASE))


def dotted(path) -> str:
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else k)
    return out


def field_of(path):
    """The field a path lies in: a coordinate or a layer radius belongs to its list."""
    return (
        path[:-1]
        if isinstance(path[-1], int) and not isinstance(parent(BASE, path)[path[-1]], dict)
        else path
    )


def names_the_field(problem: str, path) -> bool:
    """The message names the replaced field, or the platform it belongs to (geometry checks)."""
    path = field_of(path)
    return dotted(path) in problem or (
        path[0] == "enemies" and len(path) > 1 and f"enemies[{path[1]}]" in problem
    )


def parses_or_rejects(doc, source="<memory>"):
    try:
        return parse_scenario(doc, source)
    except ScenarioError as err:
        assert err.problems and all(isinstance(p, str) and p for p in err.problems)
        return err


@settings(NO_DEADLINE, max_examples=300)
@given(doc=yaml_values)
def test_no_document_crashes_the_loader(doc):
    assert isinstance(parses_or_rejects(doc), (Scenario, ScenarioError))


@settings(NO_DEADLINE, max_examples=400)
@given(path=st.sampled_from(PATHS), value=yaml_values)
def test_replacing_one_field_is_accepted_or_rejected_naming_that_field(path, value):
    result = parses_or_rejects(edited(path, value))
    if isinstance(result, ScenarioError):
        assert all(names_the_field(p, path) for p in result.problems), (
            dotted(path),
            result.problems,
        )


@settings(NO_DEADLINE, max_examples=200)
@given(
    path=st.sampled_from([p for p in PATHS if isinstance(p[-1], str)]),
    new_key=st.text(min_size=1, max_size=8),
)
def test_a_renamed_key_is_rejected_naming_it_unless_the_new_name_is_also_allowed(path, new_key):
    doc = copy.deepcopy(BASE)
    node = parent(doc, path)
    if new_key in node:
        return
    node[new_key] = node.pop(path[-1])
    result = parses_or_rejects(doc)
    renamed = dotted(path[:-1] + (new_key,))
    if isinstance(result, ScenarioError):
        assert any(
            p.startswith(f"{renamed}: unknown key")
            or p.startswith(f"{dotted(path)}: missing required key")
            or p.startswith(f"{renamed}:")
            for p in result.problems
        ), result.problems
    else:  # only a rename onto another optional key with a valid value can pass
        assert new_key in {
            "source",
            "seed",
            "deflection_deg",
            "deflection_trigger_deg",
            "disturbance_bound",
            "buffer",
            "pursuit_gain",
        }


@settings(NO_DEADLINE, max_examples=200)
@given(content=st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_no_file_content_crashes_the_loader(content):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "mission.yaml"
        path.write_bytes(content)
        try:
            load_scenario(path)
        except ScenarioError as err:
            assert err.source == str(path) and err.problems
