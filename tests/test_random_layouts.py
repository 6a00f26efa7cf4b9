"""Random layouts never fail at reset: predator_prey_v0(arena="random") and phototaxis_v0 either
refuse a crowded configuration at construction (UserError naming the argument) or reset for
every seed (issue 27, Must show 4). The generators are called directly, with the starts a reset
would draw, so that many seeds run in seconds."""

import numpy as np
import pytest

from robo_arena import phototaxis_v0, predator_prey_v0
from robo_arena.envs.phototaxis import layout
from robo_arena.envs.predator_prey import arenas
from robo_arena.errors import UserError

TEAMS = [(1, 1), (2, 2), (4, 4), (1, 4), (4, 1)]


def accepted_box_counts(n_predators, n_prey, arena_size=0.6, start_jitter=0.01):
    """Every n_boxes (0-12) that the constructor accepts for this team and arena."""
    counts = []
    for n_boxes in range(13):
        try:
            predator_prey_v0.parallel_env(arena="random", n_boxes=n_boxes, n_predators=n_predators, n_prey=n_prey,
                                          arena_size=arena_size, start_jitter=start_jitter)
        except UserError:
            continue
        counts.append(n_boxes)
    return counts


def reset_layouts(env, seeds) -> None:
    """The arena of ``reset(seed=s)`` for each seed (odd seeds with swapped starts), as reset draws it."""
    sim, config = env.unwrapped.sim, env.unwrapped.config
    for seed in seeds:
        rng = np.random.default_rng(seed)
        pose = sim._default_starts(rng, swap=seed % 2 == 1)
        arena = arenas.make_arena("random", config.arena_size, config.n_boxes, sim.spec.radius, pose[:, :2], rng)
        assert len(arena.boxes) == config.n_boxes
        assert (arena.clearance(pose[:, :2]) >= sim.spec.radius).all()


def test_crowded_random_arena_is_refused_at_construction():
    with pytest.raises(UserError, match="n_boxes=12.*allowed: n_boxes <= "):
        predator_prey_v0.parallel_env(arena="random", n_boxes=12, n_predators=4, n_prey=4)
    with pytest.raises(UserError, match="n_boxes=12"):
        predator_prey_v0.parallel_env(arena="random", n_boxes=12, arena_size=0.4)
    predator_prey_v0.parallel_env(arena="obstacles", n_boxes=12, n_predators=4, n_prey=4)  # n_boxes unused


def test_every_accepted_box_count_resets_for_many_seeds():
    for n_predators, n_prey in TEAMS:
        counts = accepted_box_counts(n_predators, n_prey)
        assert counts[:5] == [0, 1, 2, 3, 4]  # the default n_boxes=4 stays accepted
        for n_boxes in counts:
            env = predator_prey_v0.parallel_env(arena="random", n_boxes=n_boxes, n_predators=n_predators,
                                                n_prey=n_prey)
            reset_layouts(env, range(40))


def test_full_resets_at_the_seeds_that_failed_before():
    # 4v4 with 4 boxes: the seeds whose first layout leaves a box without a place
    env = predator_prey_v0.parallel_env(arena="random", n_predators=4, n_prey=4, n_boxes=4)
    failing = [seed for seed in range(60) if not _old_generator_places(env, seed)]
    assert failing, "no seed in 0-59 failed with the old generator"
    for seed in failing:
        observations, _ = env.reset(seed=seed)
        assert len(env.unwrapped.sim.arena.boxes) == 4 and len(observations) == 8


def _old_generator_places(env, seed) -> bool:
    """Whether the first layout drawn for ``seed`` placed every box (what reset used to need)."""
    sim, config = env.unwrapped.sim, env.unwrapped.config
    rng = np.random.default_rng(seed)
    pose = sim._default_starts(rng, swap=False)
    try:
        arenas._draw_boxes(config.arena_size, config.n_boxes, sim.spec.radius, pose[:, :2], rng)
    except arenas._NoRoom:
        return False
    return True


@pytest.mark.slow
@pytest.mark.parametrize("n_predators, n_prey", [team for team in TEAMS if team != (1, 1)])  # 1v1: every count below
def test_ten_thousand_consecutive_seeds_at_the_largest_accepted_box_count(n_predators, n_prey):
    n_boxes = accepted_box_counts(n_predators, n_prey)[-1]
    env = predator_prey_v0.parallel_env(arena="random", n_boxes=n_boxes, n_predators=n_predators, n_prey=n_prey)
    reset_layouts(env, range(10_000))


@pytest.mark.slow
@pytest.mark.parametrize("n_boxes", range(13))
def test_ten_thousand_consecutive_seeds_at_every_box_count_of_the_default_teams(n_boxes):
    if n_boxes not in accepted_box_counts(1, 1):
        pytest.skip(f"n_boxes={n_boxes} is refused at construction for 1v1 in 0.6 m")
    env = predator_prey_v0.parallel_env(arena="random", n_boxes=n_boxes)
    reset_layouts(env, range(10_000))


def phototaxis_runs(env, seeds) -> None:
    """The layout and starts of ``reset(seed=s)`` for each seed, drawn as reset draws them."""
    sim, config = env.unwrapped.sim, env.unwrapped.config
    r = sim.spec.radius
    for seed in seeds:
        run, poses = layout.draw_run(config.arena_width, config.arena_height, config.n_obstacles, config.n_robots,
                                     r, np.random.default_rng(seed))
        assert len(run.boxes) == config.n_obstacles and poses.shape == (config.n_robots, 3)
        assert (run.clearance(poses[:, :2]) >= r).all() and run.clearance(run.light[None])[0] >= r
        assert np.hypot(*(poses[:, :2] - run.light).T).min() >= layout.START_LIGHT_DISTANCE


def test_crowded_phototaxis_is_refused_at_construction():
    with pytest.raises(UserError, match="n_obstacles=20.*allowed: n_obstacles <= 16"):
        phototaxis_v0.parallel_env(n_obstacles=20, n_robots=4, arena_width=0.5, arena_height=0.5)
    phototaxis_v0.parallel_env(n_obstacles=20)  # the default 1.0 x 0.8 m arena holds 20


def test_phototaxis_in_a_small_arena_resets_for_every_seed():
    # 10 obstacles and 4 robots in 0.5 x 0.5 m: no seed's first layout places every obstacle
    env = phototaxis_v0.parallel_env(n_obstacles=10, n_robots=4, arena_width=0.5, arena_height=0.5)
    observations, _ = env.reset(seed=0)
    assert len(env.unwrapped.sim.layout.boxes) == 10 and len(observations) == 4
    phototaxis_runs(env, range(10))
    crowded_light = phototaxis_v0.parallel_env(n_obstacles=0, n_robots=4, arena_width=0.5, arena_height=0.5)
    phototaxis_runs(crowded_light, range(200))  # a central light leaves no start 0.3 m away for some


@pytest.mark.slow
def test_phototaxis_ten_thousand_consecutive_seeds_at_the_default_and_a_crowded_arena():
    phototaxis_runs(phototaxis_v0.parallel_env(n_robots=4), range(10_000))
    phototaxis_runs(phototaxis_v0.parallel_env(n_obstacles=0, n_robots=4, arena_width=0.5, arena_height=0.5),
                    range(10_000))
