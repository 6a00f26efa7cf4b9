"""The neuro-evolution baselines as harness methods (robo_arena.bench.methods.Method).

Every race is run in an environment from the harness's monitor, so the harness counts the
cars each generation destroys. A generation's genomes race ``k`` at a time, in the order the
algorithm asks them (best-ranked first for RankGA, seed 000 §5); the task's ghost cars mean
they do not collide. A race ends when every car has crashed or finished, or when no car has
gained a metre in 5 s (a stuck race, seed 000's time limit). A car's distance is its race
distance (``info["race_distance"]``, from the start line), so the grid's back rows do not
score the metres they drive to reach the pole car's start.

* ``ga-seed003``: seed 003's GA (10 cars a generation, the two longest survivors are the
  parents), lasers7 sensors, discrete actions, an 8-64-64-2 sigmoid network (their 2x64);
  ``ga-seed003-c5``: the same with 5 cars a generation. Fitness is the distance driven, not
  seed 003's survival time ("selects two agents which survives the longest time"): their cars
  could not stop, ours can, and survival-time selection (with or without counting a car that
  stops moving as out) breeds cars that crawl or stop before the hairpin
  (docs/baselines/evolution.md).
* ``rankga-seed000``: seed 000's RankGA (80 individuals, 8 cars per race), torcs sensors,
  manual gearbox, the 60-10-5 network; ranked by distance, then time. ``rankga-seed000-k1``,
  ``-k2``, ``-k4``, ``-k10``, ``-k16``: the same with 1, 2, 4, 10, 16 cars per race (seed 000 Table 4, on
  ``race-cars-per-race-v0`` and ``-v1``; v1 stops it after 40 generations, v0 has no 10). ``rankga-seed000-centred``: the same with re-centred network
  inputs (``inputs="centred"`` of :mod:`baselines.controllers.inputs`: rangefinders, speed and
  opponent sensors moved to where a sigmoid network responds to them; the variant that laps
  ``circuit``, see ``docs/baselines/evolution.md``).
* ``ga-seed004`` (hunt-v0): seed 004's GA evolving the predator's recurrent network against the
  BBR prey (a population of 20 instead of 100, 2 epochs per genome instead of 4, to fit a
  laptop budget); the generation's re-scored elite (below) is what the monitor evaluates. On ``evade-v0`` the same GA
  evolves the prey against the BBR predator. ``ga-seed004-light``: with the 8 ambient-light
  inputs (seed 004's setup B); ``ga-seed004-modular``: the modular network with light inputs
  (setup C).
* ``ga-seed002`` (rover-route-v0): seed 002's GA (80 genomes, elite 12, crossover 0.9, mutation
  0.03) on its [10, 10, 10, 10, 2] MLP over the ``front6`` sensors; a genome plays one episode
  with the beacon lit and one unlit and scores the sum of their Eq. 1-3 fitness.
* ``ga-seed001-trnn``, ``ga-seed001-pnn`` (phototaxis-v0): seed 001's GA (30 genotypes, mutation
  rate 0.5, PARTIAL mutation) on its recurrent TRNN with pre-selected signs (PRESEL, the paper's
  best configuration) or its plastic PNN (random init); one episode on a new layout per genome
  and generation, fitness Eq. 2, the idealised deviation-angle action. ``ga-seed001-trnn-random``,
  ``-total``, ``-random-total``: the TRNN with RANDOM init and/or TOTAL mutation (seed 001 §2.5).
* ``coevolution-seed004`` (hunt-v0, evade-v0): seed 004's co-evolution of both sides (depth-1
  hall of fame); every epoch of either population is charged, the task's side's latest
  champion is evaluated.

* The ``-paper`` presets, each its paper's method as literally as the text allows and stopping
  after the paper's generations (docs/baselines/evolution.md has their provenance tables):
  ``ga-seed001-trnn-paper`` (the designer's fixed signs, Eq. 1 with u = 0.5 on every weight,
  the best kept with 29 mutants), ``ga-seed001-pnn-paper`` (sign-only mutation),
  ``ga-seed002-paper`` (300 ms actions), ``coevolution-seed004-paper`` and ``-paper-d10``
  (populations of 100 = 5 elites x 19 mutants (+5), 4 epochs, 500 generations, depth 1 / 10),
  ``rankga-seed000-paper`` (R = 50, K = 35, 40 generations) and ``-paper-decimal`` (R = 5.0,
  K = 3.5). They offer the generation's best by its own score, not a re-scored elite.

The controller the GA methods on tasks judged by evaluation (``ga-seed004*``, ``ga-seed002``,
``ga-seed001-*``) offer to the monitor is the current generation's elite, re-scored: after each
generation its :data:`RESCORE_CANDIDATES` best genomes by their one (noisy) score each play
:data:`RESCORE_EPISODES` more monitored, charged training episodes (per reset option; fresh
seeds from a generator of their own, so the GA's own draws are those it made without them),
and the one with the best mean re-score is offered until the next generation's. A genome that
was lucky once is not offered for ever after: the offer follows the population.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baselines.controllers import (
    FeedForward,
    ModularRecurrent,
    Recurrent,
    differential_drive,
    heading_deviation,
    race_discrete_actions,
    race_torcs_actions,
)
from baselines.race_inputs import race_inputs
from baselines.evolution import GA, RankGA

STALL_STEPS = 100  # control steps (5 s) ...
STALL_DISTANCE = 1.0  # ... in which some car must gain this many metres

RESCORE_CANDIDATES = 3  # a generation's best genomes by their one score ...
RESCORE_EPISODES = 3  # ... re-scored on this many more training episodes each; the best mean is offered


def rescored_elite(genomes: np.ndarray, fitness: np.ndarray, rescore) -> np.ndarray:
    """The genome to offer after a generation: of its :data:`RESCORE_CANDIDATES` best by
    ``fitness`` (ties: the earlier), the one whose ``rescore(genome)`` (its mean score over
    :data:`RESCORE_EPISODES` more training episodes) is best (ties: the better ranked)."""
    order = np.argsort(-np.asarray(fitness, float), kind="stable")[:RESCORE_CANDIDATES]
    means = [float(rescore(genomes[i])) for i in order]
    return np.array(genomes[order[int(np.argmax(means))]], float)


@dataclass(frozen=True)
class _Setup:
    sensors: str
    action_type: str
    gearbox: str
    hidden: tuple
    n_outputs: int
    cars_per_race: int
    inputs: str = "unit"  # baselines.controllers.inputs.race_inputs: "unit" or "centred"


class NeuroEvolutionMethod:
    """Generic loop: ask a population, race it k at a time in monitored envs, tell fitness."""

    def __init__(self, name: str, setup: _Setup, make_algorithm, adapter, criteria: bool,
                 generations: int | None = None):
        self.name = name
        self.setup = setup
        self.make_algorithm = make_algorithm
        self.adapter = adapter
        self.criteria = criteria
        self.generations = generations  # None: until the monitor stops it; else return after that many

    def train(self, task, monitor, seed: int):
        setup = self.setup
        n_inputs = 60 if setup.sensors == "torcs" else 8
        network = FeedForward(n_inputs, setup.hidden, setup.n_outputs)
        rng = np.random.default_rng(seed)
        algorithm = self.make_algorithm(network.n_params, rng)
        env = monitor.make_env(
            n_cars=setup.cars_per_race, sensors=setup.sensors, action_type=setup.action_type, gearbox=setup.gearbox
        )
        while self.generations is None or algorithm.generation < self.generations:
            genomes = algorithm.ask()
            distance = np.zeros(len(genomes))
            time = np.zeros(len(genomes))
            for start in range(0, len(genomes), setup.cars_per_race):
                group = genomes[start : start + setup.cars_per_race]
                d, t = self.race(env, network, group, int(rng.integers(2**31)))
                race_length = env.unwrapped.race_length
                distance[start : start + len(group)] = np.minimum(d, race_length)
                time[start : start + len(group)] = t
            algorithm.tell(np.column_stack([distance, -time]) if self.criteria else distance)

    def race(self, env, network, group: np.ndarray, seed: int):
        """Race ``group`` (one genome per car; unused cars of the last race stand still)."""
        k = env.unwrapped.config.n_cars
        params = network.from_genomes(np.concatenate([group, np.zeros((k - len(group), group.shape[1]))]))
        observations, infos = env.reset(seed=seed)
        last = {agent: info for agent, info in infos.items()}
        agents = env.possible_agents
        steps = 0
        best_at_check, check = 0.0, 0
        while env.agents:
            obs = race_inputs(np.stack([observations[agent] for agent in agents]), self.setup.sensors,
                              self.setup.inputs)[:, None, :]
            outputs, _ = network.act(params, obs, None)
            actions = self.adapter(outputs[:, 0, :])
            if len(group) < k:
                actions[len(group) :] = 0  # padding cars: no throttle
            live = set(env.agents)
            observations, _, _, _, infos = env.step({a: actions[i] for i, a in enumerate(agents) if a in live})
            last.update(infos)
            blank = np.zeros(env.observation_space(agents[0]).shape, np.float32)  # cars out of the race
            observations = {agent: observations.get(agent, blank) for agent in agents}
            steps += 1
            if steps - check >= STALL_STEPS:
                best = max(last[agent]["distance"] for agent in agents[: len(group)])
                if best - best_at_check < STALL_DISTANCE:
                    break
                best_at_check, check = best, steps
        # race distance, not distance covered: the grid's back rows would otherwise score
        # up to 36 m more for reaching the same spot (see baselines.evaluation.race)
        distance = np.array([last[agent]["race_distance"] for agent in agents[: len(group)]])
        dt = 1.0 / env.unwrapped.config.control_hz
        time = np.array([sum(last[agent]["lap_times"]) or steps * dt for agent in agents[: len(group)]])
        return distance, time


def ga_seed003(cars_per_generation: int = 10) -> NeuroEvolutionMethod:
    setup = _Setup("lasers7", "discrete", "automatic", (64, 64), 2, cars_per_generation)
    name = "ga-seed003" if cars_per_generation == 10 else f"ga-seed003-c{cars_per_generation}"
    return NeuroEvolutionMethod(
        name, setup, lambda n, rng: GA.preset("seed003", n, rng, pop_size=cars_per_generation),
        race_discrete_actions, criteria=False,
    )


def ga_seed003_c5() -> NeuroEvolutionMethod:
    """Seed 003's GA with 5 cars a generation (their slower configuration: 10,851 cars)."""
    return ga_seed003(5)


def rankga_seed000(cars_per_race: int = 8, inputs: str = "unit") -> NeuroEvolutionMethod:
    setup = _Setup("torcs", "continuous", "manual", (10,), 5, cars_per_race, inputs)
    name = "rankga-seed000" if cars_per_race == 8 else f"rankga-seed000-k{cars_per_race}"
    name += "" if inputs == "unit" else f"-{inputs}"
    return NeuroEvolutionMethod(name, setup, lambda n, rng: RankGA(n, rng), race_torcs_actions, criteria=True)


# Seed 000 Table 3 prints the reach and the selective pressure as "R 5 0" and "K 3 5". The
# extraction splits every value of that table after its first character and inserts characters
# ("8 30" for 80, "1 .0" for 10 hidden neurons, "6 60" for 60 inputs) but drops none ("4 0" is
# 40, "6 400" is 6400, "1 .0" keeps the crossover rate's point): read so, R = 50 and K = 35.
# ``-decimal`` is the other reading, 5.0 and 3.5, that ``rankga-seed000`` runs.
SEED000_PAPER = dict(reach=50.0, selective_pressure=35.0)
SEED000_DECIMAL = dict(reach=5.0, selective_pressure=3.5)
SEED000_GENERATIONS = 40  # Table 3: 40 generations of 80 individuals


def _rankga_seed000_paper(name: str, reading: dict) -> NeuroEvolutionMethod:
    from baselines.evolution.rankga import RankGAConfig

    setup = _Setup("torcs", "continuous", "manual", (10,), 5, 8)
    return NeuroEvolutionMethod(
        name, setup, lambda n, rng: RankGA(n, rng, RankGAConfig(pop_size=80, n_generations=SEED000_GENERATIONS,
                                                                crossover_rate=1.0, **reading)),
        race_torcs_actions, criteria=True, generations=SEED000_GENERATIONS,
    )


def rankga_seed000_paper() -> NeuroEvolutionMethod:
    """Seed 000's RankGA as Table 3 reads literally: 80 individuals, 40 generations, crossover
    rate 1.0, R = 50, K = 35, 8 cars a race; it returns after the 40th generation."""
    return _rankga_seed000_paper("rankga-seed000-paper", SEED000_PAPER)


def rankga_seed000_paper_decimal() -> NeuroEvolutionMethod:
    """``rankga-seed000-paper`` with Table 3's other reading, R = 5.0 and K = 3.5."""
    return _rankga_seed000_paper("rankga-seed000-paper-decimal", SEED000_DECIMAL)


def rankga_seed000_centred() -> NeuroEvolutionMethod:
    """Seed 000's RankGA with re-centred network inputs (:mod:`baselines.controllers.inputs`)."""
    return rankga_seed000(8, inputs="centred")


def rankga_seed000_k1() -> NeuroEvolutionMethod:
    return rankga_seed000(1)


def rankga_seed000_k2() -> NeuroEvolutionMethod:
    return rankga_seed000(2)


def rankga_seed000_k4() -> NeuroEvolutionMethod:
    return rankga_seed000(4)


def rankga_seed000_k10() -> NeuroEvolutionMethod:
    return rankga_seed000(10)


def rankga_seed000_k16() -> NeuroEvolutionMethod:
    return rankga_seed000(16)


class GenomeRobot:
    """One evolved predator-prey genome as a controller (``reset(n)``, batched ``act(obs)``), the
    interface the hunt-v0 / evade-v0 evaluations and :class:`baselines.bbr.predator_prey.TeamPolicy`
    use."""

    def __init__(self, network, genome: np.ndarray):
        self.network = network
        self.genome = np.asarray(genome, float)
        self.params = network.from_genomes(self.genome[None])
        self.state = None

    def reset(self, n: int) -> None:
        self.state = self.network.init_state(1, n)

    def act(self, obs: np.ndarray) -> np.ndarray:
        outputs, self.state = self.network.act(self.params, np.asarray(obs, float)[None], self.state)
        return differential_drive(outputs[0], output_range=(-0.5, 0.5))



def play_pairing(env, policy, rng, first_epoch: int, epochs: int) -> tuple[float, float]:
    """Mean Eq. 4 fitness (predator, prey) of ``epochs`` monitored epochs with switched starts."""
    predator, prey = [], []
    for epoch in range(first_epoch, first_epoch + epochs):
        observations, infos = env.reset(seed=int(rng.integers(2**31)), options={"swap_starts": epoch % 2 == 1})
        policy.reset()
        final = dict(infos)
        while env.agents:
            observations, _, _, _, infos = env.step(policy({a: observations[a] for a in env.agents}))
            final.update(infos)
        predator.append(final["predator_0"]["fitness"])
        prey.append(final["prey_0"]["fitness"])
    return float(np.mean(predator)), float(np.mean(prey))


class HuntGAMethod:
    """Seed 004's GA (elites x mutants, scaled to ``population``) evolving one side's recurrent
    network (Eq. 1-3) against the other side's BBR: the predator on hunt-v0, the prey on evade-v0
    (``task.extra["role"]``). Each genome plays ``epochs`` monitored epochs with switched starts
    and scores its side's mean Eq. 4 fitness; the generation's re-scored elite
    (:func:`rescored_elite`) is offered to the monitor's evaluations."""

    def __init__(self, population: int = 20, epochs: int = 2, network: str = "recurrent",
                 light_sensors: bool = False, name: str = "ga-seed004"):
        if network not in ("recurrent", "modular"):
            raise ValueError(f"network={network!r}; allowed: 'recurrent', 'modular'")
        self.population = population
        self.epochs = epochs
        self.network = network
        self.light_sensors = light_sensors
        self.name = name

    def arena(self, task, monitor):
        """The monitored environment, the network, ``pairing(genome)`` (the genome's robot
        against the other side's BBR) and the learner's side (0: predator, 1: prey)."""
        from baselines.bbr.predator_prey import PredatorBBR, PreyBBR, TeamPolicy

        role = task.extra.get("role", "predator")
        env = monitor.make_env(**({"light_sensors": True} if self.light_sensors else {}))
        config = env.unwrapped.config
        n_in = env.observation_space("predator_0").shape[0]
        network = Recurrent.seed004(n_in=n_in) if self.network == "recurrent" else ModularRecurrent(n_in=n_in)

        def pairing(genome):
            if role == "predator":
                return TeamPolicy(GenomeRobot(network, genome), PreyBBR(config.rod_fov, config.light_sensors))
            return TeamPolicy(PredatorBBR(config.rod_fov, config.light_sensors), GenomeRobot(network, genome))

        return env, network, pairing, 0 if role == "predator" else 1

    def score_population(self, env, pairing, side: int, genomes, rng, epoch: int) -> tuple[np.ndarray, int]:
        """Each genome's score over ``self.epochs`` epochs from ``epoch`` on, and the next epoch."""
        fitness = np.zeros(len(genomes))
        for i, genome in enumerate(genomes):
            fitness[i] = play_pairing(env, pairing(genome), rng, epoch, self.epochs)[side]
            epoch += self.epochs
        return fitness, epoch

    def train(self, task, monitor, seed: int):
        env, network, pairing, side = self.arena(task, monitor)
        rng = np.random.default_rng(seed)
        elites = max(1, self.population // 20)
        algorithm = GA.preset("seed004", network.n_params, rng, pop_size=self.population, n_elite=elites)
        offered = {"genome": np.zeros(network.n_params)}
        monitor.register_controller(lambda: GenomeRobot(network, offered["genome"]))
        rescore_rng = np.random.default_rng([seed, 1])  # re-score seeds: not the GA's draws
        epoch = 0
        while True:
            genomes = algorithm.ask()
            fitness, epoch = self.score_population(env, pairing, side, genomes, rng, epoch)
            algorithm.tell(fitness)
            offered["genome"] = rescored_elite(
                genomes, fitness, lambda g: play_pairing(env, pairing(g), rescore_rng, 0, RESCORE_EPISODES)[side])


def ga_seed004() -> HuntGAMethod:
    return HuntGAMethod()


def ga_seed004_light() -> HuntGAMethod:
    """ga-seed004 with the 8 ambient-light sensors (seed 004 §4.1: 26 inputs instead of 18)."""
    return HuntGAMethod(light_sensors=True, name="ga-seed004-light")


def ga_seed004_modular() -> HuntGAMethod:
    """Seed 004's setup C: its modular network (2 modules of a decision neuron + 4 value neurons)
    with the ambient-light inputs; compare it with ``ga-seed004-light`` (setup B)."""
    return HuntGAMethod(network="modular", light_sensors=True, name="ga-seed004-modular")


class CoevolutionMethod:
    """Seed 004's competitive co-evolution (Listing 1: two seed 004 GAs, predators and prey, each
    played against the other's hall of fame of depth ``hof_depth``) as a harness method on
    hunt-v0 / evade-v0. Every epoch either population plays is a monitored, charged epoch; the
    latest champion of the task's side (``task.extra["role"]``) is what the monitor evaluates
    against the BBR opponent. ``coevolution-seed004`` is scaled to a laptop like ``ga-seed004``:
    populations of 20 (1 elite x 19 mutants), 2 epochs a pairing; the ``-paper`` presets run
    seed 004's 100 (5 elites x 19 mutants), 4 epochs and stop after ``generations``."""

    def __init__(self, population: int = 20, epochs: int = 2, hof_depth: int = 1, generations: int | None = None,
                 name: str = "coevolution-seed004"):
        self.population = population
        self.epochs = epochs
        self.hof_depth = hof_depth
        self.generations = generations  # None: until the monitor stops it
        self.name = name

    def coevolution(self, n_params: int, rng: np.random.Generator):
        """The two seed 004 GAs at this method's scale: ``population // 20`` elites, each the
        parent of an equal block of mutants, played against a hall of fame of ``hof_depth``."""
        from dataclasses import replace

        from baselines.evolution import GAConfig
        from baselines.evolution.coevolution import Coevolution, CoevolutionConfig
        from baselines.evolution.ga import PRESETS

        elites = max(1, self.population // 20)
        ga = GAConfig(**{**PRESETS["seed004"], "pop_size": self.population, "n_elite": elites, "n_parents": elites})
        config = CoevolutionConfig(hof_depth=self.hof_depth, ga_a=ga, ga_b=replace(ga))
        if self.generations is not None:
            config.n_generations = self.generations
        return Coevolution(n_params, n_params, rng, config)

    def train(self, task, monitor, seed: int):
        from baselines.bbr.predator_prey import TeamPolicy

        role = task.extra.get("role", "predator")
        env = monitor.make_env()
        network = Recurrent.seed004(n_in=env.observation_space("predator_0").shape[0])
        rng = np.random.default_rng(seed)
        coevolution = self.coevolution(network.n_params, rng)
        hall_of_fame = coevolution.hof_a if role == "predator" else coevolution.hof_b
        def champion() -> np.ndarray:
            return np.asarray(hall_of_fame[-1] if hall_of_fame else np.zeros(network.n_params), float)

        # keyed by the genome: an unchanged champion's score is recorded again, not replayed
        monitor.register_controller(lambda: GenomeRobot(network, champion()), key=lambda: champion().tobytes())
        epoch = 0
        while self.generations is None or coevolution.generation < self.generations:
            results = []
            for genome_predator, genome_prey in coevolution.ask():
                policy = TeamPolicy(GenomeRobot(network, genome_predator), GenomeRobot(network, genome_prey))
                results.append(play_pairing(env, policy, rng, epoch, self.epochs))
                epoch += self.epochs
            coevolution.tell(results)


def coevolution_seed004() -> CoevolutionMethod:
    return CoevolutionMethod()


SEED004_GENERATIONS = 500


def coevolution_seed004_paper() -> CoevolutionMethod:
    """Seed 004's co-evolution as §4.1 and Listing 1 run it: populations of 100 (5 elites x 19
    mutants), 4 epochs of 200 cycles a pairing (starts swapped), depth-1 hall of fame, 500
    generations."""
    return CoevolutionMethod(population=100, epochs=4, hof_depth=1, generations=SEED004_GENERATIONS,
                             name="coevolution-seed004-paper")


def coevolution_seed004_paper_d10() -> CoevolutionMethod:
    """``coevolution-seed004-paper`` with seed 004's other tournament: the last 10 champions."""
    return CoevolutionMethod(population=100, epochs=4, hof_depth=10, generations=SEED004_GENERATIONS,
                             name="coevolution-seed004-paper-d10")


class GenomeDriver:
    """One genome driving a single robot: ``{agent: obs} -> {agent: action}`` with ``reset()``,
    the controller interface of the rover and phototaxis evaluations (and of their BBRs)."""

    def __init__(self, network, genome: np.ndarray, adapter, rng_seed: int = 0):
        self.network = network
        self.genome = np.asarray(genome, float)
        self.params = network.from_genomes(self.genome[None])
        self.adapter = adapter
        self.rng_seed = rng_seed
        self.state = None

    def reset(self) -> None:
        # plastic networks draw their initial strengths: from a fixed generator, so a genome's
        # behaviour is a function of the genome
        self.state = self.network.init_state(1, 1, np.random.default_rng(self.rng_seed))

    def __call__(self, observations: dict) -> dict:
        if self.state is None:
            self.reset()
        (agent, obs), = observations.items()
        outputs, self.state = self.network.act(self.params, np.asarray(obs, float)[None, None], self.state)
        return {agent: self.adapter(outputs[0, 0])}


class EpisodeGAMethod:
    """A GA on a single-robot task: every genome plays ``len(options)`` monitored episodes (one
    per reset option, on fresh seeds) and scores the sum of its ``reward="fitness"`` returns; the
    generation's re-scored elite (:func:`rescored_elite`: its mean score over more rounds of
    ``len(options)`` episodes) is offered to the monitor's evaluations."""

    def __init__(self, name: str, preset: str, make_network, adapter, env_choices: dict, options=(None,),
                 generations: int | None = None, rescore: bool = True, **overrides):
        self.name = name
        self.preset = preset
        self.make_network = make_network
        self.adapter = adapter
        self.env_choices = env_choices
        self.options = tuple(options)
        self.generations = generations  # None: until the monitor stops it; else return after that many
        self.rescore = rescore  # False: offer the generation's best by its one score (the paper's "best")
        self.overrides = overrides

    def train(self, task, monitor, seed: int):
        env = monitor.make_env(**self.env_choices)
        network = self.make_network()
        rng = np.random.default_rng(seed)
        algorithm = GA.preset(self.preset, network.n_params, rng, **self.overrides)
        offered = {"genome": np.zeros(network.n_params)}  # offered until the first generation is told
        monitor.register_controller(lambda: GenomeDriver(network, offered["genome"], self.adapter))
        rescore_rng = np.random.default_rng([seed, 1])  # re-score seeds: not the GA's draws

        def score(genome, generator) -> float:
            return self.score_genome(env, network, genome, generator)

        while self.generations is None or algorithm.generation < self.generations:
            genomes = algorithm.ask()
            fitness = np.array([score(genome, rng) for genome in genomes])
            algorithm.tell(fitness)
            if self.rescore:
                offered["genome"] = rescored_elite(
                    genomes, fitness, lambda g: np.mean([score(g, rescore_rng) for _ in range(RESCORE_EPISODES)]))
            else:
                offered["genome"] = np.array(genomes[int(np.argmax(fitness))], float)

    def score_genome(self, env, network, genome, generator: np.random.Generator) -> float:
        """A genome's fitness: the sum of its returns over one episode per reset option, each on a
        seed drawn from ``generator``."""
        driver = GenomeDriver(network, genome, self.adapter)
        return sum(self._episode(env, driver, int(generator.integers(2**31)), option) for option in self.options)

    @staticmethod
    def _episode(env, driver: GenomeDriver, seed: int, options) -> float:
        observations, _ = env.reset(seed=seed, options=options)
        driver.reset()
        total = 0.0
        while env.agents:
            observations, rewards, *_ = env.step(driver(observations))
            total += sum(rewards.values())
        return total


def _wheels(outputs: np.ndarray) -> np.ndarray:
    return differential_drive(outputs, output_range=(0.0, 1.0)).astype(np.float32)


def _deviation(outputs: np.ndarray) -> np.ndarray:
    """Seed 001's one sigmoid output -> the deviation angle as a fraction of the maximum (the
    ``angle`` action of phototaxis_v0)."""
    return heading_deviation(outputs, max_angle=1.0)[..., None].astype(np.float32)


def ga_seed002() -> EpisodeGAMethod:
    return EpisodeGAMethod(
        "ga-seed002", "seed002", lambda: FeedForward(10, (10, 10, 10), 2), _wheels,
        env_choices=dict(sensors="front6", reward="fitness"),
        options=({"beacon": True}, {"beacon": False}),
    )


def ga_seed001_trnn() -> EpisodeGAMethod:
    return _ga_seed001_trnn_variant("ga-seed001-trnn", "presel", "partial")


def _ga_seed001_trnn_variant(name: str, init: str, mutation: str) -> EpisodeGAMethod:
    """Seed 001's TRNN with its init (``presel`` | ``random``: U[-2, 2]) x mutation (``partial``:
    R in [-0.25, 0.25] | ``total``: R in [-2, 2]) configurations, the grid of its §3."""
    from baselines.controllers import TRNN

    overrides = dict(init_mode="presel", init_high=2.0) if init == "presel" else {}
    if mutation == "total":
        overrides["mutation_scale"] = 2.0
    return EpisodeGAMethod(name, "seed001", TRNN, _deviation,
                           env_choices=dict(action_type="angle", reward="fitness"), **overrides)


def ga_seed001_trnn_random() -> EpisodeGAMethod:
    return _ga_seed001_trnn_variant("ga-seed001-trnn-random", "random", "partial")


def ga_seed001_trnn_total() -> EpisodeGAMethod:
    return _ga_seed001_trnn_variant("ga-seed001-trnn-total", "presel", "total")


def ga_seed001_trnn_random_total() -> EpisodeGAMethod:
    return _ga_seed001_trnn_variant("ga-seed001-trnn-random-total", "random", "total")


def ga_seed001_pnn() -> EpisodeGAMethod:
    from baselines.controllers import PNN

    return EpisodeGAMethod("ga-seed001-pnn", "seed001", PNN, _deviation,
                           env_choices=dict(action_type="angle", reward="fitness"))


# Seed 001's PRESEL-INIT needs "a priori weight-sign initialization" (§2.2, §2.5); the paper does
# not print its signs, so these are a designer's, chosen before any run as a Braitenberg vehicle
# for the TRNN's genome (w_in[input, hidden] row-major, then w_hh[from, to], then w_out[hidden]):
# hidden unit 0 turns left (output weight +: the deviation angle > 0 turns left), unit 1 right.
# Left: an obstacle on the right or ahead excites it, one on the left inhibits it; the light on
# the left or front-left excites it, on the front-right or right inhibits it. Right: the mirror
# (an obstacle straight ahead inhibits it, so a blocked robot turns left, not both ways). Each
# unit excites itself and inhibits the other (w_hh), so a turn, once begun, is kept.
SEED001_DESIGNER_SIGNS = (
    # w_in: inputs 0-2 distance (left, ahead, right), 3-6 light (left, front-left, front-right, right)
    -1, +1,   # distance left: inhibits left, excites right
    +1, -1,   # distance ahead
    +1, -1,   # distance right
    +1, -1,   # light left
    +1, -1,   # light front-left
    -1, +1,   # light front-right
    -1, +1,   # light right
    +1, -1,   # w_hh: from unit 0 (left) to 0, to 1
    -1, +1,   # w_hh: from unit 1 (right) to 0, to 1
    +1, -1,   # w_out: unit 0 turns left, unit 1 right
)

# Seed 001 §2.5 and §3 as literally as the text reads (docs/baselines/evolution.md, "Seed 001's
# GA as the paper ran it"): 30 genotypes, 200 generations; every weight mutated by Eq. 1,
# w += u R, with u the "fixed mutation rate of 50 %" and R ~ U[-0.25, 0.25] (PARTIAL); "the best
# of them was selected in each generation": the best genotype is kept and the other 29 are its
# mutants; the offered controller is the generation's best.
SEED001_PAPER = dict(n_elite=1, selection="equal_share", n_parents=1, mutation="uniform", mutation_rate=1.0,
                     mutation_u=0.5, mutation_scale=0.25)
SEED001_GENERATIONS = 200


def ga_seed001_trnn_paper() -> EpisodeGAMethod:
    """Seed 001's best configuration, TRNN_PRESEL_MUTPAR: the designer's signs
    (:data:`SEED001_DESIGNER_SIGNS`), strengths U[0, 2], held fixed (a strength stops at 0)."""
    from baselines.controllers import TRNN

    return EpisodeGAMethod("ga-seed001-trnn-paper", "seed001", TRNN, _deviation,
                           env_choices=dict(action_type="angle", reward="fitness"),
                           generations=SEED001_GENERATIONS, rescore=False, **SEED001_PAPER,
                           init_mode="presel", init_high=2.0, presel_sign=SEED001_DESIGNER_SIGNS,
                           presel_fixed=True)


def ga_seed001_pnn_paper() -> EpisodeGAMethod:
    """Seed 001's plastic PNN with its own mutation: "for PNN the mutation refers only to sign
    changes" (§2.5): Eq. 1 acts on the sign genes alone (a sign flips when its gene crosses 0);
    the Hebb-rule and rate genes keep their random initial values (RANDOM init, U[-2, 2])."""
    from baselines.controllers import PNN

    network = PNN()
    return EpisodeGAMethod("ga-seed001-pnn-paper", "seed001", PNN, _deviation,
                           env_choices=dict(action_type="angle", reward="fitness"),
                           generations=SEED001_GENERATIONS, rescore=False, **SEED001_PAPER,
                           mutable=(0, network.n_synapses))


def ga_seed002_paper() -> EpisodeGAMethod:
    """Seed 002's GA as its Table II gives it: ``ga-seed002`` with each action held 300 ms
    (``control_step=0.3``, "Action Duration 300 ms") and 100 generations; the offered controller
    is the generation's best."""
    return EpisodeGAMethod(
        "ga-seed002-paper", "seed002", lambda: FeedForward(10, (10, 10, 10), 2), _wheels,
        env_choices=dict(sensors="front6", reward="fitness", control_step=0.3),
        options=({"beacon": True}, {"beacon": False}), generations=100, rescore=False,
    )
