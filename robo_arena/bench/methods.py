"""The Method protocol: what the harness asks of every learning method.

A method trains on a task with the monitor's environments and a seed, and returns a
controller. It never counts its own cost: the monitor does. Training ends when the monitor
raises :class:`~robo_arena.bench.monitor.TrainingStopped` (solved, or budget spent); a
method should let that exception propagate (the harness catches it), and must not build
environments of its own.

Methods are registered by name in :data:`METHODS` as zero-argument factories, so that a grid
can name them in plain data and build them inside worker processes.
"""

from __future__ import annotations

import importlib
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

from robo_arena.bench.monitor import LearningCostMonitor
from robo_arena.bench.tasks import Task


@runtime_checkable
class Method(Protocol):
    """A learning method. ``name`` is how results and reports refer to it."""

    name: str

    def train(self, task: Task, monitor: LearningCostMonitor, seed: int) -> Any:
        """Train until the monitor stops it; return the controller learned so far."""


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
        if task.env_module.endswith("predator_prey_v0"):
            return self._hunt(task, monitor, seed)
        if task.env_module.endswith(("rover_v0", "phototaxis_v0")):
            return self._single_robot(task, monitor, seed)
        from baselines.bbr.race import RaceBBR

        env = monitor.make_env(n_cars=self.n_cars)
        driver = RaceBBR.for_env(env)
        episode_seed = np.random.default_rng(seed)
        while True:  # ends when the monitor raises TrainingStopped
            observations, _ = env.reset(seed=int(episode_seed.integers(2**31)))
            while env.agents:
                observations, *_ = env.step(driver({agent: observations[agent] for agent in env.agents}))

    def _hunt(self, task: Task, monitor: LearningCostMonitor, seed: int):
        from baselines.bbr.predator_prey import PredatorBBR, PreyBBR, TeamPolicy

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
        from baselines.bbr import bbr_for_env

        env = monitor.make_env()
        env_name = task.env_module.rsplit(".", 1)[-1]
        monitor.register_controller(lambda: bbr_for_env(env_name, env))
        driver = bbr_for_env(env_name, env)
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


def _lazy(path: str) -> Callable[[], Method]:
    """A factory that imports ``module:function`` only when the method is built, so that the
    harness does not import the baselines (or torch) until a grid names them."""

    def factory() -> Method:
        module, attribute = path.split(":")
        return getattr(importlib.import_module(module), attribute)()

    factory.__qualname__ = f"lazy({path})"
    return factory


METHODS: dict[str, Callable[[], Method]] = {
    "bbr": BBRMethod,
    "random": RandomMethod,
    "ga-seed003": _lazy("baselines.harness_methods:ga_seed003"),
    "ga-seed003-c5": _lazy("baselines.harness_methods:ga_seed003_c5"),
    "rankga-seed000": _lazy("baselines.harness_methods:rankga_seed000"),
    **{f"rankga-seed000-k{k}": _lazy(f"baselines.harness_methods:rankga_seed000_k{k}") for k in (1, 2, 4, 16)},
    "rankga-seed000-centred": _lazy("baselines.harness_methods:rankga_seed000_centred"),
    "ga-seed004": _lazy("baselines.harness_methods:ga_seed004"),
    "ga-seed004-light": _lazy("baselines.harness_methods:ga_seed004_light"),
    "ga-seed004-modular": _lazy("baselines.harness_methods:ga_seed004_modular"),
    "coevolution-seed004": _lazy("baselines.harness_methods:coevolution_seed004"),
    "ga-seed002": _lazy("baselines.harness_methods:ga_seed002"),
    "ga-seed001-trnn": _lazy("baselines.harness_methods:ga_seed001_trnn"),
    **{
        f"ga-seed001-trnn-{variant}": _lazy(f"baselines.harness_methods:ga_seed001_trnn_{variant.replace('-', '_')}")
        for variant in ("random", "total", "random-total")
    },
    "ga-seed001-pnn": _lazy("baselines.harness_methods:ga_seed001_pnn"),
    "ppo": _lazy("baselines.ppo.harness:ppo"),
    "ppo-batched": _lazy("baselines.ppo.harness:ppo_batched"),
}


def check_method(name: str) -> None:
    """ValueError naming ``name`` and the registered methods, unless it is one of them."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; known methods: {', '.join(sorted(METHODS))}")


def make_method(name: str) -> Method:
    check_method(name)
    return METHODS[name]()
