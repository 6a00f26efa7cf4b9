"""predator_prey_v0 passes PettingZoo's API, seed and render tests in every arena, 1v1 and 2v2,
with and without light sensors."""

import numpy as np
import pettingzoo
import pytest

import robo_arena  # noqa: F401  (registers the environments)
from robo_arena import predator_prey_v0
from tests.env_suite import PETTINGZOO_CHECKS

CONFIGS = [
    dict(arena=arena, n_predators=n, n_prey=n, light_sensors=light)
    for arena in ("empty", "obstacles", "random")
    for n in (1, 2)
    for light in (False, True)
]


def _id(config):
    return f"{config['arena']}-{config['n_predators']}v{config['n_prey']}-{'light' if config['light_sensors'] else 'nolight'}"


@pytest.mark.parametrize("check", PETTINGZOO_CHECKS.values(), ids=list(PETTINGZOO_CHECKS))
@pytest.mark.parametrize("config", CONFIGS, ids=_id)
def test_passes_the_pettingzoo_test(config, check):
    check(predator_prey_v0, config)


def test_registry_make():
    env = pettingzoo.make("parallel", "robo_arena/PredatorPrey-v0", n_predators=2, n_prey=3)
    assert env.possible_agents == ["predator_0", "predator_1", "prey_0", "prey_1", "prey_2"]
    aec = pettingzoo.make("aec", "robo_arena/PredatorPrey-v0")
    aec.reset(seed=1)
    assert aec.agent_selection == "predator_0"


def test_spaces_agents_and_infos():
    env = predator_prey_v0.parallel_env(light_sensors=True)
    assert env.metadata["name"] == "predator_prey_v0"
    assert env.action_space("prey_0").shape == (2,)
    observations, infos = env.reset(seed=3)
    assert set(observations) == set(infos) == {"predator_0", "prey_0"}
    for agent, obs in observations.items():
        assert obs.shape == (26,) and obs.dtype == np.float32
        assert env.observation_space(agent).contains(obs)
        assert set(infos[agent]) == {"captured", "time_to_contact", "collisions", "captures", "fitness"}
    assert env.state().shape == (8,)


def test_rgb_frame_shows_arena_and_robots():
    env = predator_prey_v0.parallel_env(arena="obstacles", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3
    from robo_arena.envs.predator_prey.rendering import BOX_COLOUR, PREDATOR, PREY

    for colour in (BOX_COLOUR, PREDATOR, PREY):
        assert (frame == np.array(colour, np.uint8)).all(axis=2).any()
    env.close()


def test_swap_starts_swaps_the_sides():
    env = predator_prey_v0.parallel_env(start_jitter=0.0, heading_jitter_deg=0.0)
    env.reset(seed=0)
    before = env.sim.position.copy()
    env.reset(seed=0, options={"swap_starts": True})
    np.testing.assert_allclose(env.sim.position, before[::-1])
    assert env.sim.heading[0] == pytest.approx(np.pi, abs=1e-9) or env.sim.heading[0] == pytest.approx(-np.pi, abs=1e-9)


def test_random_arena_changes_with_the_seed_only():
    env = predator_prey_v0.parallel_env(arena="random", n_boxes=5)
    env.reset(seed=1)
    first = env.sim.arena.boxes.copy()
    assert first.shape == (5, 4)
    env.reset(seed=1)
    np.testing.assert_array_equal(env.sim.arena.boxes, first)
    env.reset(seed=2)
    assert not np.array_equal(env.sim.arena.boxes, first)
