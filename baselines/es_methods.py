"""The standard evolution-strategy baselines as harness methods: ``cmaes`` and ``openai-es``.

On every task each runs its algorithm (:class:`baselines.evolution.CMAES`, the ``cma``
package's CMA-ES, sep-CMA above :data:`baselines.evolution.cmaes.SEP_CMA_THRESHOLD` genes;
:class:`baselines.evolution.OpenAIES`, Salimans et al. 2017) in the harness method of the task's
own GA, so the controller, the sensors, the action adapter, the episodes a genome plays and its
fitness are the GA's (:data:`TASK_RECIPES` names the GA of each task):

* race tasks: :class:`baselines.harness_methods.NeuroEvolutionMethod` with the GA's setup
  (``ga-seed003`` on race-clean-laps-v0, ``rankga-seed000`` on race-cars-per-race-v0), the
  population raced ``cars_per_race`` at a time; the population is rounded up to a multiple of it
  so no race has a standing padding car;
* hunt-v0 / evade-v0: ``ga-seed004``'s recurrent network and epochs against the BBR opponent
  (:class:`ESHuntMethod`);
* rover-route-v0, phototaxis-v0: ``ga-seed002``'s MLP, ``ga-seed001-trnn``'s TRNN, their
  episodes and fitness (:class:`ESEpisodeMethod`);
* race-clean-laps-v1: ``ga-seed003-paper``'s network, races of 10 and survival fitness
  (:class:`ESKthMethod`).

Where the monitor evaluates a controller (every task but the race), it is the distribution mean
(``algorithm.center``), the genome an ES proposes, not the best sample.

Settings, derived from the GA's initial genes (``U[low, high]``: spread ``s = (high - low) / 2``;
RankGA's ``N(0, R)``: ``s = R``): both start from one genome drawn from that distribution;
CMA-ES has ``sigma0 = s / 2`` (a quarter of the box, Hansen's rule) and cma's default
population ``4 + floor(3 ln n)`` (rounded up to whole races); OpenAI-ES has 40 samples (20 antithetic pairs), ``sigma = 0.1 s``,
Adam with step size ``0.05 s`` (the paper's ratio of step size to noise, 0.01 / 0.02) and weight
decay 0.005. ``docs/baselines/evolution.md`` has the table per task.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from baselines import harness_methods as hm
from baselines.evolution import CMAES, OpenAIES
from baselines.evolution.cmaes import SEP_CMA_THRESHOLD, CMAESConfig, default_pop_size
from baselines.evolution.ga import PRESETS
from baselines.evolution.openai_es import OpenAIESConfig
from baselines.evolution.rankga import RankGAConfig
from robo_arena.errors import UserError

OPENAI_ES_POPULATION = 40
OPENAI_ES_SIGMA = 0.1  # x the GA's initial spread
OPENAI_ES_LEARNING_RATE = 0.05  # x the GA's initial spread
CMAES_SIGMA0 = 0.5  # x the GA's initial spread
TIEBREAK_METRES_PER_STEP = 1e6  # race-clean-laps-v1: 100 laps (32 km) weigh less than one step of survival


@dataclass(frozen=True)
class Recipe:
    """How an ES runs on one task: the GA method it borrows everything from but the algorithm
    (``ga``, a :mod:`baselines.harness_methods` factory name), that GA's initial genes
    (``("uniform", low, high)`` or ``("normal", std)``) and how many samples race together."""

    ga: str
    init: tuple
    group: int = 1

    @property
    def spread(self) -> float:
        return (self.init[2] - self.init[1]) / 2 if self.init[0] == "uniform" else float(self.init[1])

    def draw(self, rng: np.random.Generator, n_params: int) -> np.ndarray:
        if self.init[0] == "uniform":
            return rng.uniform(self.init[1], self.init[2], size=n_params)
        return rng.normal(0.0, self.init[1], size=n_params)


def _uniform(preset: str) -> tuple:
    return ("uniform", PRESETS[preset]["init_low"], PRESETS[preset]["init_high"])


TASK_RECIPES = {
    "race-clean-laps-v0": Recipe("ga_seed003", _uniform("seed003"), group=10),
    "race-cars-per-race-v0": Recipe("rankga_seed000", ("normal", RankGAConfig().reach), group=8),
    "race-cars-per-race-v1": Recipe("rankga_seed000", ("normal", RankGAConfig().reach), group=8),
    "race-cars-per-race-v2": Recipe("rankga_seed000", ("normal", RankGAConfig().reach), group=8),
    "hunt-v0": Recipe("ga_seed004", _uniform("seed004")),
    "evade-v0": Recipe("ga_seed004", _uniform("seed004")),
    "rover-route-v0": Recipe("ga_seed002", _uniform("seed002")),
    "phototaxis-v0": Recipe("ga_seed001_trnn", _uniform("seed001")),
    "hunt-v1": Recipe("ga_seed004", _uniform("seed004")),
    "evade-v1": Recipe("ga_seed004", _uniform("seed004")),
    # ga-seed003-paper's first generation: U(-1, 1) (baselines.evolution.kth_ga.KthGAConfig)
    "race-clean-laps-v1": Recipe("ga_seed003_paper", ("uniform", -1.0, 1.0), group=10),
}
"""Task id -> its recipe; the tasks ``cmaes`` and ``openai-es`` are registered for."""


def make_algorithm(kind: str, recipe: Recipe, n_params: int, rng: np.random.Generator):
    """The ES ``kind`` (``"cmaes"`` | ``"openai-es"``) with the settings of the module docstring."""
    x0 = recipe.draw(rng, n_params)
    s = recipe.spread
    if kind == "cmaes":
        pop = recipe.group * math.ceil(default_pop_size(n_params) / recipe.group)
        return CMAES(n_params, rng, CMAESConfig(pop_size=pop, sigma0=CMAES_SIGMA0 * s), init=x0)
    if kind == "openai-es":
        config = OpenAIESConfig(pop_size=OPENAI_ES_POPULATION, sigma=OPENAI_ES_SIGMA * s,
                                learning_rate=OPENAI_ES_LEARNING_RATE * s)
        return OpenAIES(n_params, rng, config, init=x0)
    raise UserError(f"kind={kind!r} is not an evolution strategy; allowed: 'cmaes', 'openai-es'")


class ESEpisodeMethod(hm.EpisodeGAMethod):
    """:class:`baselines.harness_methods.EpisodeGAMethod`'s network, episodes and fitness with an
    ES; the mean of its distribution is offered to the monitor's evaluations."""

    def __init__(self, name: str, ga: hm.EpisodeGAMethod, algorithm):
        super().__init__(name, ga.preset, ga.make_network, ga.adapter, ga.env_choices, ga.options)
        self.make_algorithm = algorithm  # (n_params, rng) -> ask/tell algorithm with .center

    def train(self, task, monitor, seed: int):
        env = monitor.make_env(**self.env_choices)
        network = self.make_network()
        rng = np.random.default_rng(seed)
        algorithm = self.make_algorithm(network.n_params, rng)
        monitor.register_controller(lambda: hm.GenomeDriver(network, algorithm.center, self.adapter))
        while True:  # until the monitor raises TrainingStopped
            algorithm.tell(np.array([self.score_genome(env, network, genome, rng) for genome in algorithm.ask()]))


class ESHuntMethod(hm.HuntGAMethod):
    """:class:`baselines.harness_methods.HuntGAMethod`'s network and epochs against the other
    side's BBR with an ES; the mean of its distribution is offered to the monitor's evaluations."""

    def __init__(self, name: str, ga: hm.HuntGAMethod, algorithm):
        super().__init__(ga.population, ga.epochs, ga.network, ga.light_sensors, name)
        self.make_algorithm = algorithm

    def train(self, task, monitor, seed: int):
        env, network, pairing, side = self.arena(task, monitor)
        rng = np.random.default_rng(seed)
        algorithm = self.make_algorithm(network.n_params, rng)
        monitor.register_controller(lambda: hm.GenomeRobot(network, algorithm.center))
        epoch = 0
        while True:  # until the monitor raises TrainingStopped
            fitness, epoch = self.score_population(env, pairing, side, algorithm.ask(), rng, epoch)
            algorithm.tell(fitness)


class ESKthMethod:
    """``ga-seed003-paper``'s races with an ES: samples race 10 at a time on race-clean-laps-v1
    (the bias-free 7-64-64-2 network, ``thresholds`` actions) and score their survival, the
    control steps each stayed on the track (race distance breaks ties: :data:`TIEBREAK_METRES_PER_STEP`).
    Like the GA, a run ends (censored) once it has raced the task's budget in cars (20,000 on
    race-clean-laps-v1) without the monitor stopping it."""

    def __init__(self, name: str, algorithm):
        self.name = name
        self.make_algorithm = algorithm

    def train(self, task, monitor, seed: int):
        from baselines.ga_seed003_paper import PAPER, PaperGAMethod, car_budget, race_generation

        network = PaperGAMethod(PAPER).network()
        rng = np.random.default_rng(seed)
        algorithm = self.make_algorithm(network.n_params, rng)
        cars = PAPER.ga.cars
        budget = car_budget(task)  # the cars ga-seed003-paper may race
        env = monitor.make_env(n_cars=cars, action_type="thresholds")
        raced = 0
        while True:  # until the monitor raises TrainingStopped, or the task's cars are raced
            genomes = algorithm.ask()
            fitness = np.zeros(len(genomes))
            for start in range(0, len(genomes), cars):
                if budget is not None and raced >= budget:
                    return  # censored where the GA is: the same cars, mid-generation if need be
                survival, distance, _ = race_generation(env, network, genomes[start:start + cars],
                                                        int(rng.integers(2**31)))
                raced += cars
                fitness[start:start + cars] = survival + distance / TIEBREAK_METRES_PER_STEP
            algorithm.tell(fitness)


class ESMethod:
    """``cmaes`` or ``openai-es`` on any task of :data:`TASK_RECIPES`: builds the task's GA
    method around the ES and trains it."""

    def __init__(self, kind: str):
        if kind not in ("cmaes", "openai-es"):
            raise UserError(f"kind={kind!r} is not an evolution strategy; allowed: 'cmaes', 'openai-es'")
        self.kind = kind
        self.name = kind

    def settings(self) -> dict:
        """What decides a run besides the task and seed (part of the run store's key)."""
        return {"kind": self.kind, "recipes": {task: dataclasses.asdict(r) for task, r in TASK_RECIPES.items()},
                "cmaes_sigma0": CMAES_SIGMA0, "sep_cma_threshold": SEP_CMA_THRESHOLD,
                "openai_es": {"pop_size": OPENAI_ES_POPULATION, "sigma": OPENAI_ES_SIGMA,
                              "learning_rate": OPENAI_ES_LEARNING_RATE, "defaults": dataclasses.asdict(OpenAIESConfig())}}

    def method_for(self, task):
        """The harness method that trains on ``task`` (its GA's, with this ES)."""
        task_id = task.id.split("[", 1)[0]
        if task_id not in TASK_RECIPES:
            raise UserError(f"method {self.name!r}: task {task.id!r} has no ES recipe; allowed: "
                            f"{', '.join(TASK_RECIPES)}")
        recipe = TASK_RECIPES[task_id]

        def algorithm(n_params, rng):
            return make_algorithm(self.kind, recipe, n_params, rng)

        if recipe.ga == "ga_seed003_paper":
            return ESKthMethod(self.name, algorithm)
        ga = getattr(hm, recipe.ga)()
        if isinstance(ga, hm.EpisodeGAMethod):
            return ESEpisodeMethod(self.name, ga, algorithm)
        if isinstance(ga, hm.HuntGAMethod):
            return ESHuntMethod(self.name, ga, algorithm)
        return hm.NeuroEvolutionMethod(self.name, ga.setup, algorithm, ga.adapter, ga.criteria)

    def train(self, task, monitor, seed: int):
        self.method_for(task).train(task, monitor, seed)


def cmaes() -> ESMethod:
    return ESMethod("cmaes")


def openai_es() -> ESMethod:
    return ESMethod("openai-es")


__all__ = ["ESMethod", "ESEpisodeMethod", "ESHuntMethod", "Recipe", "TASK_RECIPES", "make_algorithm",
           "cmaes", "openai_es"]
