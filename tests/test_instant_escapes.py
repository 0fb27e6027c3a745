"""What the safety filter's instant-bank escapes (a speed floor, no command rate limit) cover.

They are checked in closed form (:meth:`Escapes.at`: an arc at the normal limit, the speed-up
along the heading, the dash) and flown by the step law (:func:`escape_states`). docs/aircraft.md
(Limits) states what the difference between the two leaves covered.
"""

import numpy as np
import pytest

from uav_mpc.assumptions import SAFETY_MARGIN_M
from uav_mpc.planners.safety import Escapes, escape_states


@pytest.mark.parametrize("dt", [0.2, 0.5])
def test_a_flown_instant_bank_escape_runs_ahead_of_the_one_checked_within_the_margin_across(dt):
    rng = np.random.default_rng(1)
    along, across = [], []
    for _ in range(15):
        e = Escapes(60.0, 20.0, speed_min=float(rng.uniform(5, 25)),
                    accel_normal_max=float(rng.uniform(5, 20)),
                    accel_forward_max=float(rng.uniform(1, 10)), wind=rng.uniform(-8, 8, 2))
        a = rng.uniform(0, 2 * np.pi)
        v = rng.uniform(e.speed_min, 60.0) * np.array([np.cos(a), np.sin(a)]) + e.wind
        checked, _, heads = e.at(np.zeros(2), v)
        steps = int(np.ceil(e.times[-1] / dt))
        t = np.arange(steps + 1) * dt
        for h, head in enumerate(heads):
            flown = escape_states(np.r_[0.0, 0.0, v, 0.0, 0.0], head, dt, steps, e)[:, :2]
            at = np.column_stack([np.interp(t, np.r_[0.0, e.times], np.r_[0.0, checked[h, :, i]])
                                  for i in range(2)])
            gap = flown - at
            along.append(gap @ head)
            across.append(np.abs(gap @ np.array([-head[1], head[0]])))
    assert max(map(np.max, across)) < SAFETY_MARGIN_M  # across its heading: within the margin
    assert min(map(np.min, along)) > -SAFETY_MARGIN_M  # never far behind the one checked
    assert max(map(np.max, along)) > SAFETY_MARGIN_M  # but ahead by more than the margin
