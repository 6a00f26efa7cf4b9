"""check_action_batch: its one-concatenation path for well-formed numpy actions gives exactly
what the general per-row check gives, and anything else still goes through that check."""

import numpy as np
import pytest
from gymnasium import spaces

from robo_arena.errors import UserError
from robo_arena.sim.validation import check_action_batch, check_action_rows

BOX = spaces.Box(np.array([-1, 0, 0], np.float32), np.array([1, 1, 1], np.float32), dtype=np.float32)
AGENTS = [f"car_{i}" for i in range(5)]


def _general(values, space):
    return check_action_rows(values, space, str)


@pytest.mark.parametrize("dtypes", [
    [np.float32] * 5, [np.float64] * 5, [np.int64] * 5, [np.float16] * 5,
    [np.float32, np.float64, np.int32, np.uint8, np.float16],
])
def test_numpy_actions_are_clipped_as_the_general_check_clips_them(dtypes):
    rng = np.random.default_rng(0)
    for live in (AGENTS, AGENTS[:1], AGENTS[1:4]):
        values = [(rng.normal(0.0, 2.0, 3) * 3).astype(dtype) for dtype, _ in zip(dtypes, live)]
        values[0][0] = -0.0  # signed zeros stay as the general check leaves them
        actions = dict(zip(live, values))
        batch = check_action_batch(actions, live, AGENTS, BOX)
        expected = _general(values, BOX)
        assert batch.dtype == np.float64 and batch.shape == (len(live), 3)
        assert batch.tobytes() == expected.tobytes()
        assert (batch >= BOX.low).all() and (batch <= BOX.high).all()
    assert (np.abs(np.concatenate(values).astype(float)) > 1).any()  # some were clipped


def test_lists_tuples_and_mixed_shapes_take_the_general_check():
    actions = {"car_0": [0.5, 2.0, -1.0], "car_1": (0.1, 0.2, 0.3), "car_2": np.array([[0.0, 1.0, 0.5]])}
    with pytest.raises(UserError, match="car_2"):  # a (1, 3) array is not a (3,) action
        check_action_batch(actions, AGENTS[:3], AGENTS, BOX)
    del actions["car_2"]
    batch = check_action_batch(actions, AGENTS[:2], AGENTS, BOX)
    assert batch.tolist() == [[0.5, 1.0, 0.0], [0.1, 0.2, 0.3]]


@pytest.mark.parametrize("bad, message", [
    (np.array([True, False, True]), "car_1.*bool"),
    (np.array([0.0, np.nan, 0.0]), "car_1.*NaN"),
    (np.array([0.0, np.inf, 0.0]), "car_1.*infinity"),
    (np.array([1 + 1j, 0, 0]), "car_1.*complex"),
    (np.array(["a", "b", "c"]), "car_1"),
    (np.zeros(4), "car_1.*shape"),
])
def test_a_bad_action_among_good_ones_is_refused_naming_its_agent(bad, message):
    actions = {"car_0": np.zeros(3, np.float32), "car_1": bad, "car_2": np.ones(3, np.float32)}
    with pytest.raises(UserError, match=message):
        check_action_batch(actions, AGENTS[:3], AGENTS, BOX)


def test_a_space_with_other_bounds_is_clipped_to_its_own():
    """The float64 bounds kept per space follow each space (two spaces, one shape)."""
    wide = spaces.Box(-5.0, 5.0, (3,), np.float64)
    values = {"car_0": np.array([-3.0, 3.0, 0.5])}
    assert check_action_batch(values, ["car_0"], AGENTS, wide).tolist() == [[-3.0, 3.0, 0.5]]
    assert check_action_batch(values, ["car_0"], AGENTS, BOX).tolist() == [[-1.0, 1.0, 0.5]]
    assert check_action_batch(values, ["car_0"], AGENTS, wide).tolist() == [[-3.0, 3.0, 0.5]]


def test_huge_finite_actions_whose_sum_overflows_are_clipped_not_refused():
    actions = {"car_0": np.array([1e308, 1e308, 1e308]), "car_1": np.array([-1e308, 0.5, 1e308])}
    assert check_action_batch(actions, AGENTS[:2], AGENTS, BOX).tolist() == [[1.0, 1.0, 1.0], [-1.0, 0.5, 1.0]]
