"""Random layouts: drawn as the issue describes, solvable by construction (disjoint
ranges with an open corridor between any two and around start and target), deterministic per
seed, and written as scenario files that load back unchanged."""

import itertools

import numpy as np
import pytest
from conftest import SCENARIOS

from uav_mpc.layouts import KINDS, draw_layout, draw_layouts, write_layouts
from uav_mpc.scenario import load_scenario, scenario_dict

LAYOUTS = {kind: draw_layouts(40, 11, kind) for kind in ("moderate", "dense")}
LAYOUTS["field"] = draw_layouts(8, 11, "field")
LAYOUTS["ringed"] = draw_layouts(40, 11, "ringed")


def outer(e):
    return e.range + e.buffer


@pytest.mark.parametrize("kind", ["moderate", "dense", "field", "ringed"])
def test_every_layout_has_the_corridors_of_its_kind_between_ranges_and_around_start_and_target(
    kind,
):
    corridor = KINDS[kind].corridor
    for s in LAYOUTS[kind]:
        for a, b in itertools.combinations(s.enemies, 2):
            assert (
                np.linalg.norm(a.position - b.position) - outer(a) - outer(b) >= corridor
            ), s.name
        for e in s.enemies:
            for point in (s.uav.position, s.target.position):
                assert np.linalg.norm(point - e.position) - outer(e) >= corridor, s.name


@pytest.mark.parametrize("kind", ["moderate", "dense"])
def test_platforms_pursuers_sample_time_horizon_and_noise_are_drawn_in_the_issues_ranges(kind):
    layouts = LAYOUTS[kind]
    for s in layouts:
        speeds = [e.speed_max for e in s.enemies if e.speed_max > 0]
        assert 4 <= len(s.enemies) <= 9 and 2 <= len(speeds) <= 6
        assert all(10 <= v <= KINDS[kind].pursuer_speed_max for v in speeds)
        assert (
            s.uav.speed_max == 60.0
            and 2500 <= np.linalg.norm(s.uav.position - s.target.position) <= 3500
        )
        assert s.planner.dt in (0.2, 0.5) and 8 <= s.planner.horizon <= 20
        assert (
            0 <= s.noise.process_std <= 2
            and s.noise.process_bound == 3
            and 0 <= s.noise.measurement_std <= 3
        )
        assert all(1 <= e.layer <= len(s.defence_layers) for e in s.enemies)
    # the draws vary: both sample times, several horizons and platform counts, GPS noise near 3 m
    assert {s.planner.dt for s in layouts} == {0.2, 0.5}
    assert (
        len({s.planner.horizon for s in layouts}) >= 6
        and len({len(s.enemies) for s in layouts}) >= 4
    )
    assert max(s.noise.measurement_std for s in layouts) > 2.5


def test_dense_layouts_are_more_crowded_than_moderate_ones():
    def narrowest(s):
        return min(
            np.linalg.norm(a.position - b.position) - outer(a) - outer(b)
            for a, b in itertools.combinations(s.enemies, 2)
        )

    assert np.median([narrowest(s) for s in LAYOUTS["dense"]]) < np.median(
        [narrowest(s) for s in LAYOUTS["moderate"]]
    )


def test_layouts_are_deterministic_per_seed_and_layout_i_does_not_depend_on_the_count():
    a, b = draw_layouts(5, 3, "mixed"), draw_layouts(8, 3, "mixed")
    assert [scenario_dict(s) for s in a] == [scenario_dict(s) for s in b[:5]]
    assert [s.name for s in a] == [f"mixed-s3-{i:03d}" for i in range(5)]
    assert scenario_dict(draw_layouts(1, 4, "mixed")[0]) != scenario_dict(a[0])
    assert {s.source for s in b} == {
        "uav_mpc.layouts, kind moderate",
        "uav_mpc.layouts, kind dense",
    }


def test_a_written_layout_loads_back_as_the_same_scenario(tmp_path):
    layouts = draw_layouts(3, 5, "dense")
    paths = write_layouts(layouts, tmp_path / "layouts")
    assert [p.name for p in paths] == [f"{s.name}.yaml" for s in layouts]
    for s, p in zip(layouts, paths):
        assert scenario_dict(load_scenario(p)) == scenario_dict(s)


def test_a_shipped_scenario_survives_the_round_trip(tmp_path):
    from uav_mpc.scenario import write_scenario

    s = load_scenario(SCENARIOS / "thesis-7.1.yaml")
    assert scenario_dict(load_scenario(write_scenario(s, tmp_path / "t.yaml"))) == scenario_dict(s)


def test_an_unknown_kind_is_rejected_with_the_choices():
    with pytest.raises(
        ValueError,
        match="kind: expected one of moderate, dense, field, ringed, mixed, got 'crowded'",
    ):
        draw_layout(np.random.default_rng(0), "crowded")


def test_a_field_is_a_large_threat_picture_across_a_long_track_that_mixed_never_draws():
    for s in LAYOUTS["field"]:
        speeds = [e.speed_max for e in s.enemies if e.speed_max > 0]
        assert 40 <= len(s.enemies) <= 100 and 2 <= len(speeds) <= 6
        assert all(10 <= v <= 25 for v in speeds)
        assert 12000 <= np.linalg.norm(s.uav.position - s.target.position) <= 16000
        assert s.max_time == 600.0 and s.source == "uav_mpc.layouts, kind field"
    assert max(len(s.enemies) for s in LAYOUTS["field"]) > 70
    assert "uav_mpc.layouts, kind field" not in {s.source for s in draw_layouts(40, 11, "mixed")}


def test_a_ringed_target_has_platforms_at_every_bearing_and_pursuers_up_to_45_m_s():
    for s in LAYOUTS["ringed"]:
        mobile = [e.speed_max for e in s.enemies if e.speed_max > 0]
        assert 4 <= len(s.enemies) - len(mobile) <= 6 and 3 <= len(mobile) <= 6
        assert all(10 <= v <= 45 for v in mobile)
        offsets = [e.position - s.target.position for e in s.enemies]
        bearings = np.sort([np.arctan2(d[1], d[0]) for d in offsets])
        gaps = np.diff(np.append(bearings, bearings[0] + 2 * np.pi))
        assert gaps.max() < np.radians(90), s.name  # no quarter of the compass is open
        assert s.source == "uav_mpc.layouts, kind ringed"
    assert max(max(e.speed_max for e in s.enemies) for s in LAYOUTS["ringed"]) > 40
    assert "uav_mpc.layouts, kind ringed" not in {s.source for s in draw_layouts(40, 11, "mixed")}
