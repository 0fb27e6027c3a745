"""What a node accepts from the graph (uav_mpc.gate): the expected publisher, the step, volume."""

import math

import numpy as np

from uav_mpc.assumptions import COMMAND_BOX_TOLERANCE, REMATCH_SILENCE_S
from uav_mpc.gate import (
    AHEAD,
    ANY,
    FOREIGN,
    NON_FINITE,
    OUT_OF_BOX,
    STALE,
    Publisher,
    RateLimit,
    Rejections,
    SourceMatch,
    bounded_put,
    command_rejection,
    nearest,
)

PLANNER, RESTARTED, ROGUE = b"\x01" * 16, b"\x02" * 16, b"\x03" * 16


def test_the_first_publisher_under_the_expected_name_is_trusted_and_others_are_not():
    m = SourceMatch("/planner")
    assert m.update([Publisher("/rogue", ROGUE), Publisher("/planner", PLANNER)], now=0.0)
    assert m.trusts(PLANNER) and not m.trusts(ROGUE)


def test_a_newcomer_with_the_same_name_does_not_replace_a_live_planner():
    m = SourceMatch("/planner")
    m.update([Publisher("/planner", PLANNER)], now=0.0)
    m.heard(PLANNER, now=10.0)
    assert (
        m.update([Publisher("/planner", PLANNER), Publisher("/planner", ROGUE)], now=10.5,
                 sender=ROGUE) is None
    )
    assert m.trusts(PLANNER) and not m.trusts(ROGUE)


def test_a_restarted_planner_replaces_a_silent_one_that_lingers_in_the_graph():
    m = SourceMatch("/planner")
    m.update([Publisher("/planner", PLANNER)], now=0.0)
    m.heard(PLANNER, now=1.0)
    both = [Publisher("/planner", PLANNER), Publisher("/planner", RESTARTED)]
    assert m.update(both, now=1.0 + REMATCH_SILENCE_S / 2, sender=RESTARTED) is None
    assert "silent" in m.update(both, now=1.0 + 2 * REMATCH_SILENCE_S, sender=RESTARTED)
    assert m.trusts(RESTARTED) and not m.trusts(PLANNER)


def test_a_restarted_planner_is_trusted_once_the_dead_one_left_the_graph():
    m = SourceMatch("/planner")
    m.update([Publisher("/planner", PLANNER)], now=0.0)
    assert "left" in m.update([], now=1.0)
    assert not m.trusts(PLANNER)
    m.update([Publisher("/planner", RESTARTED)], now=2.0)
    assert m.trusts(RESTARTED)


def test_a_matched_planner_that_never_published_is_replaced_by_one_that_does_after_the_silence():
    """A planner SIGKILLed before its first command lingers in the graph; its restart wins."""
    m = SourceMatch("/planner")
    m.update([Publisher("/planner", PLANNER)], now=0.0)
    both = [Publisher("/planner", PLANNER), Publisher("/planner", RESTARTED)]
    assert m.update(both, now=REMATCH_SILENCE_S / 2, sender=RESTARTED) is None
    assert "silent" in m.update(both, now=2 * REMATCH_SILENCE_S, sender=RESTARTED)
    assert m.trusts(RESTARTED) and not m.trusts(PLANNER)


def test_of_several_claimants_at_the_first_look_the_first_to_send_is_trusted():
    m = SourceMatch("/planner")
    both = [Publisher("/planner", PLANNER), Publisher("/planner", ROGUE)]
    assert m.update(both, now=0.0) is None and not m.trusts(PLANNER) and not m.trusts(ROGUE)
    assert "trusting" in m.update(both, now=0.1, sender=PLANNER)
    assert m.trusts(PLANNER) and not m.trusts(ROGUE)
    m.heard(PLANNER, now=0.2)
    assert m.update(both, now=0.3, sender=ROGUE) is None and not m.trusts(ROGUE)


def test_a_match_is_identified_while_its_node_has_a_publisher_matched():
    m = SourceMatch("/planner")
    assert not m.identified()
    m.update([Publisher("/rogue", ROGUE)], now=0.0)
    assert not m.identified()
    m.update([Publisher("/planner", PLANNER)], now=1.0)
    assert m.identified()
    m.update([], now=2.0)
    assert not m.identified()
    assert SourceMatch(ANY).identified()


def test_any_trusts_everyone():
    m = SourceMatch(ANY)
    assert m.update([Publisher("/x", ROGUE)], now=0.0) is None and m.trusts(ROGUE)


def test_a_command_is_flown_only_from_the_planner_for_the_current_step_finite_and_in_the_box():
    t, a = 1_000_000_000, 20.0
    assert command_rejection(True, t, t, [a, -a], a) is None
    assert command_rejection(True, t, t, [a + COMMAND_BOX_TOLERANCE / 2, 0], a) is None
    assert command_rejection(False, t, t, [0, 0], a) == FOREIGN
    assert command_rejection(True, t - 1, t, [0, 0], a) == STALE
    assert command_rejection(True, t + 1, t, [0, 0], a) == AHEAD
    assert command_rejection(True, t, t, [math.nan, 0], a) == NON_FINITE
    assert command_rejection(True, t, t, [0, -math.inf], a) == NON_FINITE
    assert command_rejection(True, t, t, [0, a + 1e-3], a) == OUT_OF_BOX


def test_rejections_are_counted_by_reason_and_reported_once_per_growth():
    r = Rejections()
    assert not r.changed()
    r.add(FOREIGN, 3)
    r.add(STALE)
    assert r.total == 4 and r.counts[FOREIGN] == 3
    assert r.changed() and not r.changed()
    assert r.text() == f"3 {FOREIGN}, 1 {STALE}"


def test_the_rate_limit_passes_a_burst_then_the_sustained_rate():
    limit = RateLimit(rate_hz=100.0, burst=10)
    assert sum(limit.allow(0.0) for _ in range(50)) == 10
    passed = sum(limit.allow(1.0 + i * 1e-4) for i in range(10_000))  # 10 kHz for 1 s
    assert 100 <= passed <= 111


def test_a_bounded_buffer_drops_what_is_stamped_farthest_ahead():
    d = {}
    for s in (5, 1, 3):
        assert bounded_put(d, s, s, limit=3) is None
    assert bounded_put(d, 9, 9, limit=3) == 9 and sorted(d) == [1, 3, 5]
    assert bounded_put(d, 2, 2, limit=3) == 5 and sorted(d) == [1, 2, 3]


def test_an_oversized_picture_keeps_the_nearest_platforms_in_order():
    pos = np.array([[1000.0, 0], [10, 0], [500, 0], [20, 0], [np.nan, 0]])
    assert nearest(pos, np.zeros(2), 10).tolist() == [0, 1, 2, 3, 4]
    assert nearest(pos, np.zeros(2), 3).tolist() == [1, 3, 4]
