"""Every environment is registered under robo_arena/<Name>-v0, parallel and AEC, and takes its
arguments through pettingzoo.make."""

import pettingzoo
import pytest

import robo_arena  # noqa: F401  (registers the environments)

CASES = [
    ("robo_arena/Race-v0", dict(n_cars=3), ["car_0", "car_1", "car_2"]),
    ("robo_arena/PredatorPrey-v0", dict(n_predators=2, n_prey=1), ["predator_0", "predator_1", "prey_0"]),
    ("robo_arena/Rover-v0", dict(n_rovers=2), ["rover_0", "rover_1"]),
    ("robo_arena/Phototaxis-v0", dict(n_robots=4), ["robot_0", "robot_1", "robot_2", "robot_3"]),
]


@pytest.mark.parametrize("env_id, kwargs, agents", CASES, ids=[case[0] for case in CASES])
def test_make_parallel_and_aec(env_id, kwargs, agents):
    parallel = pettingzoo.make("parallel", env_id, **kwargs)
    assert parallel.possible_agents == agents
    observations, _ = parallel.reset(seed=0)
    assert sorted(observations) == sorted(agents)
    aec = pettingzoo.make("aec", env_id, **kwargs)
    aec.reset(seed=0)
    assert aec.agent_selection == agents[0]


def test_every_versioned_module_is_registered():
    assert set(robo_arena._ENVIRONMENTS.values()) == {
        "robo_arena.race_v0", "robo_arena.predator_prey_v0", "robo_arena.rover_v0", "robo_arena.phototaxis_v0"}
