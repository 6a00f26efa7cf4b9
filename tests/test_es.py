"""The standard evolution strategies: CMA-ES through the ``cma`` package and OpenAI-ES (Salimans et
al. 2017) behind the ask/tell interface, and ``cmaes`` / ``openai-es`` through the harness."""

import importlib.metadata

import numpy as np
import pytest

import cma  # noqa: E402

from baselines.evolution import CMAES, CMAESConfig, OpenAIES, OpenAIESConfig  # noqa: E402
from baselines.evolution.cmaes import SEP_CMA_THRESHOLD, default_pop_size  # noqa: E402
from baselines.evolution.openai_es import centred_ranks  # noqa: E402
from robo_arena.bench.grid import RunSpec, run_one  # noqa: E402
from robo_arena.bench.methods import make_method  # noqa: E402
from robo_arena.bench.registry import method_entries  # noqa: E402
from robo_arena.bench.tasks import TASKS  # noqa: E402


def sphere(x):
    """Maximised: minus the squared distance to (1, 1, ..., 1)."""
    return -np.sum((np.atleast_2d(x) - 1.0) ** 2, axis=1)


# ---- CMA-ES -----------------------------------------------------------------------------


def test_cmaes_solves_the_sphere_through_ask_tell():
    algorithm = CMAES(8, np.random.default_rng(0), CMAESConfig(sigma0=0.5))
    for _ in range(150):
        algorithm.tell(sphere(algorithm.ask()))
    assert algorithm.generation == 150
    assert np.allclose(algorithm.center, 1.0, atol=1e-3)
    assert algorithm.best_fitness > -1e-5


def test_cmaes_moves_its_mean_as_cma_does_for_the_same_samples():
    """The adapter is cma.CMAEvolutionStrategy: driven by the same normal draws and told the
    negated fitness, a bare cma instance has the same mean and step size after every generation."""
    x0 = np.linspace(-1, 1, 6)
    algorithm = CMAES(6, np.random.default_rng(7), CMAESConfig(pop_size=10, sigma0=0.3), init=x0)
    assert isinstance(algorithm.es, cma.CMAEvolutionStrategy)
    rng = np.random.default_rng(7)
    bare = cma.CMAEvolutionStrategy(x0, 0.3, {"popsize": 10, "randn": lambda *s: rng.standard_normal(s),
                                              "seed": np.nan, "verbose": -9, "verb_log": 0, "verb_disp": 0})
    for _ in range(20):
        population = algorithm.ask()
        samples = bare.ask()
        assert np.array_equal(population, np.array(samples))
        algorithm.tell(sphere(population))
        bare.tell(samples, list(-sphere(np.array(samples))))
        assert np.array_equal(algorithm.center, bare.mean) and algorithm.sigma == bare.sigma
    assert not np.allclose(algorithm.center, x0)


def test_cmaes_uses_sep_cma_above_the_threshold_and_ranks_criteria():
    small = CMAES(SEP_CMA_THRESHOLD, np.random.default_rng(0))
    large = CMAES(SEP_CMA_THRESHOLD + 1, np.random.default_rng(0))
    assert (small.diagonal, large.diagonal) == (False, True)
    assert large.es.opts["CMA_diagonal"] is True and small.pop_size == default_pop_size(SEP_CMA_THRESHOLD) == 24
    # two criteria, lexicographic, and a NaN row: cma is told ranks (0 = best)
    algorithm = CMAES(3, np.random.default_rng(1), CMAESConfig(pop_size=4))
    algorithm.ask()
    told = []
    algorithm.es.tell = lambda samples, values: told.append(values)
    algorithm.tell(np.array([[1.0, 0.0], [2.0, -5.0], [np.nan, 9.0], [2.0, -1.0]]))
    assert told == [[2.0, 1.0, 3.0, 0.0]]


def test_cmaes_is_a_function_of_its_generator_and_refuses_checkpoints():
    def run(global_seed):
        np.random.seed(global_seed)  # cma's global seeding is off: this must not matter
        algorithm = CMAES(5, np.random.default_rng(3), CMAESConfig(pop_size=6))
        for _ in range(10):
            algorithm.tell(sphere(algorithm.ask()))
        return algorithm.center

    assert np.array_equal(run(1), run(2))
    with pytest.raises(NotImplementedError, match="pickle"):
        CMAES(5, np.random.default_rng(0)).state_dict()
    with pytest.raises(ValueError, match="sigma0"):
        CMAES(5, np.random.default_rng(0), CMAESConfig(sigma0=0.0))


# ---- OpenAI-ES --------------------------------------------------------------------------


def test_openai_es_asks_antithetic_pairs():
    config = OpenAIESConfig(pop_size=6, sigma=0.2)
    theta = np.array([0.5, -1.0, 2.0])
    algorithm = OpenAIES(3, np.random.default_rng(0), config, init=theta)
    population = algorithm.ask()
    assert population.shape == (6, 3)
    assert np.allclose(population[:3] + population[3:], 2 * theta)  # theta + s eps, theta - s eps
    assert np.allclose((population[:3] - theta) / 0.2, algorithm.noise)
    with pytest.raises(ValueError, match="pop_size"):
        OpenAIES(3, np.random.default_rng(0), OpenAIESConfig(pop_size=5))


def test_centred_ranks_span_minus_half_to_half():
    fitness = np.array([3.0, -1.0, 10.0, np.nan, 0.0])
    from baselines.evolution import rank_order

    assert np.allclose(centred_ranks(rank_order(fitness)), [0.25, -0.25, 0.5, -0.5, 0.0])


@pytest.mark.parametrize("optimizer", ["sgd", "adam"])
def test_openai_es_update_is_the_papers_formula(optimizer):
    """One tell on a known fitness vector moves theta by the hand-computed update: centred ranks,
    g = sum_i (u_i+ - u_i-) eps_i / (n sigma), the optimiser on -g + weight_decay theta."""
    n, sigma, lr, wd = 4, 0.5, 0.1, 0.01
    theta0 = np.array([1.0, -2.0])
    config = OpenAIESConfig(pop_size=n, sigma=sigma, learning_rate=lr, optimizer=optimizer, momentum=0.5,
                            weight_decay=wd)
    algorithm = OpenAIES(2, np.random.default_rng(0), config, init=theta0)
    algorithm.ask()
    eps = algorithm.noise.copy()  # rows: eps_1, eps_2; the population is +eps_1, +eps_2, -eps_1, -eps_2
    fitness = np.array([5.0, 1.0, 2.0, 7.0])  # best-first order 3, 0, 2, 1 -> u = (1/6, -1/2, -1/6, 1/2)
    u = np.array([1 / 6, -1 / 2, -1 / 6, 1 / 2])
    g = ((u[0] - u[2]) * eps[0] + (u[1] - u[3]) * eps[1]) / (n * sigma)
    grad = -g + wd * theta0
    if optimizer == "sgd":  # v = 0.5 * 0 + 0.5 grad; theta -= lr v
        expected = theta0 - lr * 0.5 * grad
    else:  # Adam's first step: m = 0.1 grad, v = 0.001 grad^2, bias-corrected step lr * sign(grad)
        m, v = 0.1 * grad, 0.001 * grad**2
        a = lr * np.sqrt(1 - 0.999) / (1 - 0.9)
        expected = theta0 - a * m / (np.sqrt(v) + 1e-8)
    algorithm.tell(fitness)
    assert np.allclose(algorithm.center, expected, rtol=1e-12, atol=1e-12)
    assert not np.allclose(expected, theta0)


@pytest.mark.parametrize("optimizer, lr", [("adam", 0.05), ("sgd", 0.02)])
def test_openai_es_solves_the_sphere(optimizer, lr):
    config = OpenAIESConfig(pop_size=20, sigma=0.05, learning_rate=lr, optimizer=optimizer, weight_decay=0.0)
    algorithm = OpenAIES(5, np.random.default_rng(0), config)
    start = float(sphere(algorithm.center)[0])
    for _ in range(150):
        algorithm.tell(sphere(algorithm.ask()))
    assert start == -5.0 and float(sphere(algorithm.center)[0]) > -0.01


def test_openai_es_checkpoint_resumes_bit_identically():

    def fresh():
        return OpenAIES(4, np.random.default_rng(5), OpenAIESConfig(pop_size=8))

    algorithm = fresh()
    for _ in range(3):
        algorithm.tell(sphere(algorithm.ask()))
    pending = algorithm.ask()
    state = algorithm.state_dict()
    resumed = fresh()
    resumed.load_state_dict(state)
    for a in (algorithm, resumed):
        a.tell(sphere(pending))
        a.tell(sphere(a.ask()))
    assert np.array_equal(algorithm.center, resumed.center) and np.array_equal(algorithm.m, resumed.m)
    assert resumed.steps == 5


# ---- through the harness ----------------------------------------------------------------


def test_es_methods_are_registered_for_every_task_with_a_recipe():
    from baselines.es_methods import TASK_RECIPES

    assert set(TASK_RECIPES) == set(TASKS)  # every task of the harness
    for name in ("cmaes", "openai-es"):
        assert method_entries()[name].tasks() == list(TASKS)


def test_es_methods_use_the_task_ga_controllers():
    from baselines import harness_methods as hm
    from baselines.es_methods import ESEpisodeMethod, ESHuntMethod
    from baselines.evolution import GA, RankGA

    method = make_method("cmaes")
    race = method.method_for(TASKS["race-clean-laps-v0"])
    assert race.setup == hm.ga_seed003().setup and race.adapter is hm.race_discrete_actions
    algorithm = race.make_algorithm(4866, np.random.default_rng(0))
    assert isinstance(algorithm, CMAES) and algorithm.diagonal and algorithm.pop_size % 10 == 0
    torcs = method.method_for(TASKS["race-cars-per-race-v0"])
    assert torcs.setup == hm.rankga_seed000().setup and torcs.criteria
    assert not torcs.make_algorithm(665, np.random.default_rng(0)).diagonal
    hunt = make_method("openai-es").method_for(TASKS["evade-v0"])
    assert isinstance(hunt, ESHuntMethod) and hunt.network == "recurrent" and hunt.epochs == 2
    photo = make_method("openai-es").method_for(TASKS["phototaxis-v0"])
    assert isinstance(photo, ESEpisodeMethod) and photo.make_network is hm.ga_seed001_trnn().make_network
    es = photo.make_algorithm(20, np.random.default_rng(0))
    assert isinstance(es, OpenAIES) and not isinstance(es, (GA, RankGA))
    assert es.config.sigma == pytest.approx(0.2) and np.abs(es.center).max() <= 2.0  # seed 001's U[-2, 2]


@pytest.mark.parametrize("method", ["cmaes", "openai-es"])
@pytest.mark.parametrize("task", sorted(TASKS))
def test_es_method_runs_through_the_harness_and_is_charged(method, task):
    result = run_one(RunSpec(task, method, 0, budget=1500))
    assert result["stop_reason"] in ("budget", "solved")
    assert result["agent_steps"] >= 1500 and result["episodes"] > 0
    assert result["cost"] > 0 or result["cost_name"] == "cars_destroyed"  # no crash is no cost
    if method == "cmaes":  # the record names the cma release that ran
        assert result["provenance"]["packages"]["cma"] == importlib.metadata.version("cma")


@pytest.mark.parametrize("method, task", [("cmaes", "phototaxis-v0"), ("openai-es", "rover-route-v0")])
def test_es_method_is_deterministic(method, task):
    keep = ("cost", "agent_steps", "episodes", "best_progress", "curve", "evaluations", "stop_reason")
    first, second = (run_one(RunSpec(task, method, 3, budget=2500)) for _ in range(2))
    assert {k: first[k] for k in keep} == {k: second[k] for k in keep}


def test_es_methods_train_from_the_command_line(capsys):
    from robo_arena.cli import main

    assert main(["list"]) == 0
    listing = capsys.readouterr().out
    assert "cmaes" in listing and "openai-es" in listing
    assert main(["train", "openai-es", "--task", "phototaxis-v0", "--budget", "800"]) == 0
    out = capsys.readouterr().out
    assert "openai-es" in out and "budget" in out


@pytest.mark.parametrize("method", ["cmaes", "openai-es"])
def test_es_on_race_clean_laps_v1_stops_at_the_tasks_cars_like_the_ga(method):
    """The ES race ga-seed003-paper's 10-car races and end, censored, at the task's budget in cars
    (its generations x 10 cars), as the GA does: here 3 generations, 30 cars, well inside the
    monitor's budget (which would stop a run that raced on by raising TrainingStopped)."""
    import dataclasses

    from robo_arena.bench.monitor import LearningCostMonitor

    task = TASKS["race-clean-laps-v1"]
    short = dataclasses.replace(task, extra={**task.extra, "generations": 3})
    monitor = LearningCostMonitor(short, budget=20_000)  # the 30 cars take about 1,300 agent-steps
    make_method(method).method_for(short).train(short, monitor, 2)  # returns by itself
    record = monitor.summary()
    assert not record["solved"] and record["attempts"] == 30
