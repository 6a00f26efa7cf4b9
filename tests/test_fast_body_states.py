"""FastBodyStates reads and writes what BodyStates reads and writes, for one space and several
(the race's spaces, a robot arena's), also after pickling; a space that gained a body is refused
instead of overrun."""

import pickle

import numpy as np
import pymunk
import pytest

from robo_arena.sim.fast_states import FastBodyStates, fast_body_states
from robo_arena.envs.race.config import RaceConfig
from robo_arena.envs.race.simulation import RaceSimulation
from robo_arena.sim.world import BodyStates


def _sim(n_races):
    sim = RaceSimulation(RaceConfig(n_cars=3, sensors="lasers7"), n_races=n_races)
    sim.reset(np.random.default_rng(0))
    return sim


@pytest.mark.parametrize("n_races", [1, 9])  # one space; three spaces of up to four races
def test_reads_and_writes_are_those_of_body_states(n_races):
    sim = _sim(n_races)
    assert isinstance(sim.states, FastBodyStates)
    reference = BodyStates(sim.spaces, [len(space.bodies) for space in sim.spaces])
    rng = np.random.default_rng(1)
    for _ in range(5):
        velocities = rng.normal(0.0, 10.0, (sim.n, 3))
        sim.states.write_velocities(velocities)
        np.testing.assert_array_equal(reference.read()[:, 3:6], velocities)
        for space in sim.spaces:
            space.step(0.02)
        np.testing.assert_array_equal(sim.states.read(), reference.read())
        reference.write_velocities(-velocities)
        np.testing.assert_array_equal(sim.states.read()[:, 3:6], -velocities)
    np.testing.assert_array_equal(sim.states.read()[:, 1:3], [body.position for body in sim.bodies])
    assert sim.states.read() is not sim.states.read()  # each read is a new array


def test_a_pickled_copy_reads_its_own_spaces():
    sim = _sim(5)
    copy = pickle.loads(pickle.dumps(sim))
    np.testing.assert_array_equal(copy.states.read(), sim.states.read())
    copy.states.write_velocities(np.ones((copy.n, 3)))
    for space in copy.spaces:
        space.step(0.1)
    assert not np.array_equal(copy.states.read(), sim.states.read())
    np.testing.assert_array_equal(copy.states.read(), BodyStates(copy.spaces, [3 * 4, 3 * 1]).read())


def test_a_body_added_after_the_buffers_were_made_is_refused():
    space = pymunk.Space()
    bodies = [pymunk.Body(1.0, 1.0) for _ in range(2)]
    for body in bodies:
        space.add(body, pymunk.Circle(body, 0.5))
    states = fast_body_states([space], [2])
    states.read()
    for _ in range(4):  # more than the buffer's free room
        extra = pymunk.Body(1.0, 1.0)
        space.add(extra, pymunk.Circle(extra, 0.5))
    with pytest.raises(RuntimeError, match="bodies must stay"):
        states.read()


def test_a_robot_arena_reads_and_writes_as_body_states():
    """predator_prey_v0, rover_v0 and phototaxis_v0 build their spaces with build_robot_space:
    its states are FastBodyStates, read and written as BodyStates would."""
    from robo_arena import predator_prey_v0

    env = predator_prey_v0.parallel_env(n_predators=2, n_prey=2)
    env.reset(seed=0)
    states = env.unwrapped.sim.states
    assert isinstance(states, FastBodyStates)
    reference = BodyStates(states.spaces[0], states.n_dynamic)
    velocities = np.random.default_rng(2).normal(0.0, 0.1, (states.n_dynamic, 3))
    states.write_velocities(velocities)
    np.testing.assert_array_equal(reference.read()[:, 3:6], velocities)
    states.spaces[0].step(0.05)
    np.testing.assert_array_equal(states.read(), reference.read())
