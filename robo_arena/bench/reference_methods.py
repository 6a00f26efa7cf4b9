"""The harness's two reference methods: the environment's heuristic policy and random actions.

They need no baseline: ``bbr`` plays the heuristic policy that lives beside each environment
(:mod:`robo_arena.envs.heuristics`: a solvability and cost-floor reference), ``random`` samples
the action spaces (the floor every learning method should beat). :mod:`robo_arena.bench.registry`
registers both; every other method registers itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from robo_arena.bench.method_fit import drives

if TYPE_CHECKING:
    from robo_arena.bench.monitor import LearningCostMonitor
    from robo_arena.bench.tasks import Task

# The environments BBRMethod plays: those with a heuristic policy (robo_arena.envs.heuristics).
ANY_ENVIRONMENT_WITH_A_HEURISTIC = (
    "robo_arena.race_v0", "robo_arena.predator_prey_v0", "robo_arena.rover_v0", "robo_arena.phototaxis_v0",
)
# What the race BBR drives (robo_arena.envs.race.heuristic.RaceBBR): every sensor preset and
# action type; lasers7_raw (no speed entry) only on the kinematic car, whose speed it reckons.
BBR_DRIVES = (drives("robo_arena.race_v0", sensors=("torcs", "lasers7", "lasers7_raw"),
                     action_type=("continuous", "discrete", "thresholds")),)


def bbr_misfit(task: Task) -> str | None:
    """Why the BBR cannot play ``task`` (:data:`BBR_DRIVES`), or None where it can."""
    return "; ".join(reason for rule in BBR_DRIVES if (reason := rule.misfit(task))) or None


class BBRMethod:
    """The environment's hand-coded controller: nothing to learn, it just plays (a
    solvability and cost-floor reference: whatever it costs is charged like any method's).

    On the race it drives the task's car(s); on hunt-v0 / evade-v0 the BBR predator plays the
    BBR prey and the side the task learns (``task.extra["role"]``) offers itself for evaluation;
    on rover-route-v0 and phototaxis-v0 the robot's BBR plays and is offered for evaluation.
    """

    name = "bbr"

    def __init__(self, n_cars: int = 1):
        self.n_cars = n_cars

    def train(self, task: Task, monitor: LearningCostMonitor, seed: int):
        if task.env_name == "predator_prey_v0":
            return self._hunt(task, monitor, seed)
        if task.env_name in ("rover_v0", "phototaxis_v0"):
            return self._single_robot(task, monitor, seed)
        from robo_arena.envs.race.heuristic import RaceBBR

        env = monitor.make_env(n_cars=self.n_cars)
        driver = RaceBBR.for_env(env)
        episode_seed = np.random.default_rng(seed)
        while True:  # ends when the monitor raises TrainingStopped
            observations, _ = env.reset(seed=int(episode_seed.integers(2**31)))
            driver.reset()
            while env.agents:
                observations, *_ = env.step(driver({agent: observations[agent] for agent in env.agents}))

    def _hunt(self, task: Task, monitor: LearningCostMonitor, seed: int):
        from robo_arena.envs.predator_prey.heuristic import PredatorBBR, PreyBBR, TeamPolicy

        env = monitor.make_env()
        config = env.unwrapped.config
        learner = PreyBBR if task.extra.get("role") == "prey" else PredatorBBR
        monitor.register_controller(lambda: learner(config.rod_fov, config.light_sensors))
        policy = TeamPolicy.for_env(env)
        rng = np.random.default_rng(seed)
        epoch = 0
        while True:
            observations, _ = env.reset(seed=int(rng.integers(2**31)), options={"swap_starts": epoch % 2 == 1})
            policy.reset()
            while env.agents:
                observations, *_ = env.step(policy({agent: observations[agent] for agent in env.agents}))
            epoch += 1

    def _single_robot(self, task: Task, monitor: LearningCostMonitor, seed: int):
        """rover-route-v0, phototaxis-v0: the BBR plays episodes, and is offered for evaluation."""
        from robo_arena.envs.heuristics import heuristic_for_env

        env = monitor.make_env()
        env_name = task.env_name
        monitor.register_controller(lambda: heuristic_for_env(env_name, env))
        driver = heuristic_for_env(env_name, env)
        rng = np.random.default_rng(seed)
        while True:
            observations, _ = env.reset(seed=int(rng.integers(2**31)))
            driver.reset()
            while env.agents:
                observations, *_ = env.step(driver({agent: observations[agent] for agent in env.agents}))


class RandomMethod:
    """Uniformly random actions: the floor every learning method should beat."""

    name = "random"

    def __init__(self, n_cars: int = 8):
        self.n_cars = n_cars

    def train(self, task: Task, monitor: LearningCostMonitor, seed: int):
        env = monitor.make_env(n_cars=self.n_cars)
        rng = np.random.default_rng(seed)
        for agent in env.possible_agents:
            env.action_space(agent).seed(int(rng.integers(2**31)))
        while True:
            env.reset(seed=int(rng.integers(2**31)))
            while env.agents:
                env.step({agent: env.action_space(agent).sample() for agent in env.agents})
