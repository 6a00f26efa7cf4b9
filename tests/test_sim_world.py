"""The pymunk helpers shared by the environments (robo_arena.sim.world)."""

from __future__ import annotations

import numpy as np
import pymunk
import pytest

from robo_arena.sim.world import BodyStates, make_space


def _space_with_bodies(positions):
    space = make_space()
    bodies = []
    for x, y in positions:
        body = pymunk.Body(1.0, 1.0)
        body.position = (x, y)
        space.add(body, pymunk.Circle(body, 0.5))
        bodies.append(body)
    return space, bodies


def test_body_states_of_several_spaces_are_rows_space_after_space():
    first, first_bodies = _space_with_bodies([(1.0, 2.0), (3.0, 4.0)])
    second, second_bodies = _space_with_bodies([(5.0, 6.0), (7.0, 8.0), (9.0, 10.0)])
    states = BodyStates([first, second], [2, 3])
    assert np.array_equal(states.read()[:, 1:3], [[1, 2], [3, 4], [5, 6], [7, 8], [9, 10]])
    velocities = np.arange(15.0).reshape(5, 3)
    states.write_velocities(velocities)
    for row, body in enumerate(first_bodies + second_bodies):
        assert (body.velocity.x, body.velocity.y, body.angular_velocity) == tuple(velocities[row])
    assert np.array_equal(states.read()[:, 3:6], velocities)
    single = BodyStates(second, 3)  # one space: the same rows as that space's part
    assert np.array_equal(single.read(), states.read()[2:])


def test_body_states_needs_one_count_per_space():
    space, _ = _space_with_bodies([(0.0, 0.0)])
    with pytest.raises(ValueError, match="2 spaces but 1 dynamic body counts"):
        BodyStates([space, space], [1])
