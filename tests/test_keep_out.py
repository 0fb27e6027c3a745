"""The keep-out stage's slack groups: one slack per distinct key, numbered as np.unique does."""

import numpy as np

from uav_mpc.planners.stages.keep_out import key_groups


def test_key_groups_number_the_rows_as_numpys_unique_rows_do():
    rng = np.random.default_rng(23)
    for size in (0, 1, 7, 440):
        keys = np.column_stack([rng.integers(0, 3, size), rng.integers(0, 30, size),
                                rng.integers(-1, 6, size), rng.integers(0, 2, size)])
        expected = np.unique(keys, axis=0, return_inverse=True)[1].ravel()
        assert np.array_equal(key_groups(keys), expected)


def test_rows_share_a_group_exactly_when_their_keys_are_equal():
    keys = np.array([[0, 5, -1, 0], [1, 0, 2, 1], [0, 5, -1, 0], [0, 5, 3, 0], [1, 0, 2, 1]])
    assert key_groups(keys).tolist() == [0, 2, 0, 1, 2]
