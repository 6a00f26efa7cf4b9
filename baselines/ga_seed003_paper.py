"""``ga-seed003-paper`` and its ablations: seed 003's GA as literally as its text allows, on
``race-clean-laps-v1`` (docs/baselines/evolution.md has the provenance table).

A generation is one race of k = 10 cars (``n_cars=10``, ghost cars, the task's ``thresholds``
actions): every car drives seed 003's 7-64-64-2 sigmoid network without bias units over the 7
raw laser distances, and the race runs until every car is out (crashed, stalled by the task's
stall rule, or at the time limit): "when all the cars get destroyed, it starts a new
generation" (§3.3); the run ends (censored) after the task's budget in generations
(``task.extra["generations"]``: 2,000 on race-clean-laps-v1) if the monitor has not stopped it
by then. A car's survival is the number of control steps it stayed on the track
(Unity's frames: the paper's update runs once a frame); the two longest survivors are the
parents of :class:`baselines.evolution.kth_ga.KthGA` (ties: the car further along its race,
then the lower slot).

Ablations, one deviation each (``ABLATIONS``): ``+distance`` (parents by race distance, the
v0 preset's fitness), ``+elite`` (the two parents race again, unmutated), ``+crossover-each``
(a fresh crossover for every child), ``+uniform11`` (mutation draws U(-1, 1)), ``+fixed-p``
(p = 0.05 throughout), ``+literal-compare`` (the pseudocode's ``p < RandomFloat``: replace
with probability 1 - p), ``+bias`` (bias units in every layer).

``ga-seed003-paper-c5`` is not an ablation but the paper's other setting: 5 cars a generation
(§3.3 "5 or 10 cars", Table 4.2's second column), everything else as ``ga-seed003-paper``. The
task's budget is one of cars (its generations x its 10 cars a generation: 20,000 on
race-clean-laps-v1), so a 5-car run may race twice the generations.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from baselines.controllers import FeedForward
from baselines.evolution.kth_ga import KthGA, KthGAConfig

N_LASERS = 7  # §3.4: "a total of 7 lasers, thus the size of the input layer will also be 7"
HIDDEN = (64, 64)  # §3.4, §3.5: "2x64"
FITNESSES = ("survival", "distance")


@dataclass(frozen=True)
class PaperSetup:
    """One variant: the GA's configuration, the fitness and the network's bias units."""

    name: str
    ga: KthGAConfig = field(default_factory=KthGAConfig)
    fitness: str = "survival"
    bias: bool = False


PAPER = PaperSetup("ga-seed003-paper")
ABLATIONS = {
    f"{PAPER.name}+distance": ("parents by race distance, not survival time", dict(fitness="distance")),
    f"{PAPER.name}+elite": ("the two parents race again unmutated (8 mutated copies)", dict(ga=dict(n_elite=2))),
    f"{PAPER.name}+crossover-each": ("a fresh crossover for every child", dict(ga=dict(children="each"))),
    f"{PAPER.name}+uniform11": ("mutation draws U(-1, 1), not U(0, 1)", dict(ga=dict(replace_low=-1.0))),
    f"{PAPER.name}+fixed-p": ("p = 0.05 fixed, not lowered as laps improve", dict(ga=dict(p_min=0.05))),
    f"{PAPER.name}+literal-compare": ("replace a weight with probability 1 - p (the pseudocode's p < RandomFloat)",
                                      dict(ga=dict(compare="literal"))),
    f"{PAPER.name}+bias": ("a bias unit in every layer", dict(bias=True)),
}


# The paper's own other settings (not deviations from it): §3.3's "5 or 10 cars" a generation.
PAPER_C5 = replace(PAPER, name=f"{PAPER.name}-c5", ga=replace(PAPER.ga, cars=5))
SETTINGS = {PAPER.name: PAPER, PAPER_C5.name: PAPER_C5}


def setup_of(name: str) -> PaperSetup:
    """The :class:`PaperSetup` of ``ga-seed003-paper``, ``ga-seed003-paper-c5`` or one of the
    :data:`ABLATIONS`."""
    if name in SETTINGS:
        return SETTINGS[name]
    if name not in ABLATIONS:
        raise ValueError(f"unknown variant {name!r}; known: {[*SETTINGS, *ABLATIONS]}")
    change = dict(ABLATIONS[name][1])
    ga = replace(PAPER.ga, **change.pop("ga", {}))
    return replace(PAPER, name=name, ga=ga, **change)


class PaperGAMethod:
    """Seed 003's GA on a monitored race of ``setup.ga.cars`` cars a generation."""

    def __init__(self, setup: PaperSetup = PAPER):
        if setup.fitness not in FITNESSES:
            raise ValueError(f"fitness={setup.fitness!r}; allowed: {list(FITNESSES)}")
        self.setup = setup
        self.name = setup.name
        self.history: list[dict] = []  # per generation: survival, distance, laps, p (for tests and figures)

    def network(self) -> FeedForward:
        return FeedForward(N_LASERS, HIDDEN, 2, bias=self.setup.bias)

    def train(self, task, monitor, seed: int):
        setup = self.setup
        network = self.network()
        rng = np.random.default_rng(seed)
        algorithm = KthGA(network.n_params, rng, setup.ga)
        env = monitor.make_env(n_cars=setup.ga.cars, action_type="thresholds")
        generations = generations_of(task, setup.ga.cars)
        while generations is None or algorithm.generation < generations:  # or the monitor stops it
            genomes = algorithm.ask()
            survival, distance, laps = race_generation(env, network, genomes, int(rng.integers(2**31)))
            self.history.append(dict(survival=survival, distance=distance, laps=laps, p=algorithm.p))
            if setup.fitness == "survival":
                algorithm.tell(survival, tiebreak=distance, laps=laps)
            else:
                algorithm.tell(distance, tiebreak=survival, laps=laps)


def car_budget(task) -> int | None:
    """The task's budget in cars (``task.extra["generations"]`` x its cars a generation: 20,000 on
    race-clean-laps-v1), or None if it has no budget in generations."""
    generations = task.extra.get("generations")
    if generations is None:
        return None
    return generations * int(task.env_kwargs["n_cars"])


def generations_of(task, cars: int) -> int | None:
    """The generations of ``cars`` cars that the task's :func:`car_budget` allows (None: no such
    budget), so 5 cars a generation race twice the generations of 10."""
    budget = car_budget(task)
    return None if budget is None else budget // cars


def race_generation(env, network, genomes: np.ndarray, seed: int):
    """Race one generation (car i drives genome i) until every car is out: each car's survival
    (control steps on the track), race distance (m) and clean laps."""
    agents = env.possible_agents
    k = len(agents)
    if len(genomes) != k:
        raise ValueError(f"{len(genomes)} genomes for a race of {k} cars")
    params = network.from_genomes(genomes)
    observations, infos = env.reset(seed=seed)
    last = dict(infos)
    survival = np.zeros(k)
    steps = 0
    blank = np.zeros(env.observation_space(agents[0]).shape, np.float32)
    while env.agents:
        obs = np.stack([observations.get(agent, blank) for agent in agents]).astype(float)[:, None, :]
        outputs, _ = network.act(params, obs, None)
        outputs = outputs[:, 0, :].astype(np.float32)
        observations, _, _, _, infos = env.step({agent: outputs[i] for i, agent in enumerate(agents)
                                                 if agent in env.agents})
        last.update(infos)
        steps += 1
        live = set(env.agents)
        for i, agent in enumerate(agents):
            if agent in infos and agent not in live and survival[i] == 0:
                survival[i] = steps
    distance = np.array([float(last[agent]["race_distance"]) for agent in agents])
    laps = np.array([int(last[agent]["clean_laps"]) for agent in agents])
    return survival, distance, laps


def ga_seed003_paper() -> PaperGAMethod:
    return PaperGAMethod(PAPER)


def ga_seed003_paper_c5() -> PaperGAMethod:
    """ga-seed003-paper with 5 cars a generation (the paper's other setting, Table 4.2)."""
    return PaperGAMethod(PAPER_C5)


def _variant(name: str):
    def factory() -> PaperGAMethod:
        return PaperGAMethod(setup_of(name))

    factory.__name__ = "ga_seed003_paper_" + name.split("+")[1].replace("-", "_")
    factory.__doc__ = f"{name}: {ABLATIONS[name][0]}."
    return factory


for _name in ABLATIONS:
    _factory = _variant(_name)
    globals()[_factory.__name__] = _factory
