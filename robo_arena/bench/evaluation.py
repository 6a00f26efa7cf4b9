"""Evaluation functions of tasks whose success is judged on fixed evaluation episodes.

They run in environments of their own (not the monitor's), so their episodes are never
charged, and on fixed seeds, so every method is judged on the same epochs.
"""

from __future__ import annotations

import importlib

import numpy as np


def _play_against_bbr(task, controller, role: str, epochs: int, seed: int) -> float:
    """Capture rate over ``epochs`` epochs with switched starts (seed 004), epoch e on seed
    ``seed + e``, of ``controller`` playing ``role`` against the other side's BBR."""
    from robo_arena.envs.predator_prey.heuristic import PredatorBBR, PreyBBR, TeamPolicy, play_epochs

    env = importlib.import_module(task.env_module).parallel_env(**dict(task.env_kwargs))
    config = env.config
    if role == "predator":
        predator, prey = controller, PreyBBR(config.rod_fov, config.light_sensors)
    else:
        predator, prey = PredatorBBR(config.rod_fov, config.light_sensors), controller
    policy = TeamPolicy(predator, prey, config.n_predators, config.n_prey)
    try:
        return float(play_epochs(env, policy, epochs, seed)["capture_rate"])
    finally:
        env.close()


def hunt_capture_rate(task, predator, epochs: int, seed: int) -> float:
    """Capture rate of ``predator`` (an object with ``reset(n)`` and batched ``act(obs)``, like
    :class:`baselines.bbr.predator_prey.PredatorBBR`) against the BBR prey."""
    return _play_against_bbr(task, predator, "predator", epochs, seed)


def evade_escape_rate(task, prey, epochs: int, seed: int) -> float:
    """Share of the prey that ``prey`` (``reset(n)``, batched ``act(obs)``, like
    :class:`baselines.bbr.predator_prey.PreyBBR`) keeps out of the BBR predator's reach."""
    return 1.0 - _play_against_bbr(task, prey, "prey", epochs, seed)


EPOCH_BLOCK = 4  # seed 004 §4.1: "Fitness is evaluated in 4 epochs", start sides switched every epoch


def _play_pool(task, controller, role: str, epochs: int, seed: int) -> list:
    """Seed 004 fitness (:class:`~robo_arena.envs.predator_prey.fitness.EpochFitness`) of every
    epoch of ``controller`` playing ``role`` against the task's opponent pool
    (``task.evaluation["pool"]``): epoch e on seed ``seed + e``, start sides switched on odd e,
    against opponent ``(e // 4) % len(pool)``: blocks of 4 epochs per opponent, in pool order."""
    from robo_arena.envs.predator_prey.fitness import play_epoch
    from robo_arena.envs.predator_prey.heuristic import TeamPolicy
    from robo_arena.envs.predator_prey.opponents import load_pool
    from robo_arena.errors import UserError

    pool = load_pool(task.evaluation["pool"], "prey" if role == "predator" else "predator")
    if not isinstance(epochs, int) or epochs < 1 or epochs % (EPOCH_BLOCK * len(pool)):
        raise UserError(f"epochs={epochs!r} is not allowed for {task.id}: its pool has {len(pool)} opponents, each "
                        f"played in blocks of {EPOCH_BLOCK} epochs; allowed: a multiple of {EPOCH_BLOCK * len(pool)}")
    env = importlib.import_module(task.env_module).parallel_env(**dict(task.env_kwargs))
    config = env.config
    results = []
    try:
        for epoch in range(epochs):
            if epoch % EPOCH_BLOCK == 0:
                opponent = pool[(epoch // EPOCH_BLOCK) % len(pool)].make(config)
            teams = (controller, opponent) if role == "predator" else (opponent, controller)
            policy = TeamPolicy(*teams, config.n_predators, config.n_prey)
            results.append(play_epoch(env, policy, seed + epoch, swap_starts=epoch % 2 == 1))
    finally:
        env.close()
    return results


def hunt_pool_fitness(task, predator, epochs: int, seed: int) -> float:
    """Seed 004's predator fitness ``1 - Tc / T`` (Eq. 4), the mean over ``epochs`` epochs of
    ``predator`` (``reset(n)``, batched ``act(obs)``, like
    :class:`baselines.bbr.predator_prey.PredatorBBR`) against the task's prey pool."""
    return float(np.mean([result.predator for result in _play_pool(task, predator, "predator", epochs, seed)]))


def evade_pool_avoidance(task, prey, epochs: int, seed: int) -> float:
    """Seed 004's prey fitness of its fitness definition 2 (Eq. 5: forward, collision-free
    motion until the contact), the mean over ``epochs`` epochs of ``prey`` (``reset(n)``, batched
    ``act(obs)``, like :class:`baselines.bbr.predator_prey.PreyBBR`) against the task's predator pool."""
    return float(np.mean([result.prey_avoidance for result in _play_pool(task, prey, "prey", epochs, seed)]))


def _play_episodes(task, controller, epochs: int, seed: int, options, succeeded) -> float:
    """Share of ``epochs`` single-robot episodes (episode e on seed ``seed + e`` with
    ``options(e)``) whose final info ``succeeded(info)`` says so; ``controller`` maps an
    observation dict to an action dict and is ``reset()`` before every episode (if it can be)."""
    env = importlib.import_module(task.env_module).parallel_env(**dict(task.env_kwargs))
    agent = env.possible_agents[0]
    successes = 0
    try:
        for episode in range(epochs):
            observations, infos = env.reset(seed=seed + episode, options=options(episode))
            if hasattr(controller, "reset"):
                controller.reset()
            final = dict(infos[agent])
            while env.agents:
                observations, _, _, _, infos = env.step(controller({a: observations[a] for a in env.agents}))
                final.update(infos.get(agent, {}))
            successes += bool(succeeded(final))
    finally:
        env.close()
    return successes / epochs


def rover_route_success(task, controller, epochs: int, seed: int) -> float:
    """Share of ``epochs`` episodes, beacon lit in the even ones and unlit in the odd ones (5 + 5
    for rover-route-v0), in which the rover reached the zone by the correct route without a
    single collision. ``controller``: ``{agent: obs} -> {agent: wheels}``, like
    :class:`baselines.bbr.rover.RoverBBR`."""
    return _play_episodes(
        task, controller, epochs, seed,
        options=lambda episode: {"beacon": episode % 2 == 0},
        succeeded=lambda info: info["reached_goal"] and info["correct_route"] and info["collisions"] == 0,
    )


def phototaxis_reach_rate(task, controller, epochs: int, seed: int) -> float:
    """Share of ``epochs`` new random layouts in which the robot reached the light.
    ``controller``: ``{agent: obs} -> {agent: action}``, like
    :class:`baselines.bbr.phototaxis.PhototaxisBBR`."""
    return _play_episodes(task, controller, epochs, seed, options=lambda episode: None,
                          succeeded=lambda info: info["reached_light"])


def evaluator(task):
    """The task's evaluation function (``task.evaluation["function"]``)."""
    module, name = task.evaluation["function"].split(":")
    return getattr(importlib.import_module(module), name)
