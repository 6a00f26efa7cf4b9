"""The ``-paper`` presets apply their papers' operators (issue 24; docs/baselines/evolution.md)."""

import numpy as np
import pytest

from baselines import harness_methods
from baselines.evolution import GA, GAConfig
from robo_arena.bench.methods import make_method
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task


def _ga(method, n_params):
    return GA.preset(method.preset, n_params, np.random.default_rng(0), **method.overrides)


def _one_generation(ga, rng):
    """Ask and tell the initial population with random fitness; return (its best, the next population)."""
    genomes = ga.ask()
    fitness = rng.random(len(genomes))
    ga.tell(fitness)
    return genomes[int(np.argmax(fitness))], ga.ask()


def test_seed001_trnn_paper_starts_from_the_designers_signs_and_keeps_them():
    method = make_method("ga-seed001-trnn-paper")
    ga = _ga(method, 20)
    signs = np.array(harness_methods.SEED001_DESIGNER_SIGNS, float)
    rng = np.random.default_rng(1)
    genomes = ga.ask()
    assert genomes.shape == (30, 20)  # no pre-selection round of random sign patterns
    assert (np.sign(genomes) == signs).all() and np.abs(genomes).max() <= 2.0
    ga.tell(rng.random(30))
    for _ in range(30):  # strengths drift down to 0 and stop there; no sign ever flips
        genomes = ga.ask()
        assert (signs * genomes >= 0).all()
        ga.tell(rng.random(30))
    assert (genomes == 0).any()  # the clip at 0 was reached, so it was what held the signs


def test_seed001_paper_breeds_every_child_from_the_generations_best_with_eq1():
    ga = _ga(make_method("ga-seed001-trnn-paper"), 20)
    best, population = _one_generation(ga, np.random.default_rng(2))
    assert population.shape == (30, 20)
    np.testing.assert_array_equal(population[0], best)  # "the best ... was selected"
    change = np.abs(population[1:] - best)
    assert change.max() <= 0.5 * 0.25 + 1e-12  # w += u R: u = 0.5, R ~ U[-0.25, 0.25]
    moved = change > 0
    assert moved.mean() > 0.9  # every weight is mutated (a few stop at the 0 clip)


def test_seed001_pnn_paper_mutates_signs_only():
    method = make_method("ga-seed001-pnn-paper")
    network = method.make_network()
    s = network.n_synapses
    ga = _ga(method, network.n_params)
    best, population = _one_generation(ga, np.random.default_rng(3))
    np.testing.assert_array_equal(population[:, s:], np.broadcast_to(best[s:], population[:, s:].shape))
    assert (population[1:, :s] != best[:s]).all()  # every sign gene takes an Eq. 1 step


def test_seed002_paper_holds_each_action_300_ms():
    task = get_task("rover-route-v0")
    monitor = LearningCostMonitor(task, budget=1500)
    with pytest.raises(TrainingStopped):
        make_method("ga-seed002-paper").train(task, monitor, 0)
    assert monitor.env_choices["control_step"] == 0.3
    assert task.make_env(**monitor.env_choices).unwrapped.config.control_step == 0.3
    record = monitor.record
    assert record.agent_steps / record.episodes <= 60.0 / 0.3 + 1  # 60 s episodes, 200 actions at most
    assert make_method("ga-seed002").env_choices.get("control_step", 0.064) == 0.064


@pytest.mark.parametrize("name, depth", [("coevolution-seed004-paper", 1), ("coevolution-seed004-paper-d10", 10)])
def test_seed004_paper_is_5_elites_x_19_mutants_of_100(name, depth):
    method = make_method(name)
    assert (method.population, method.epochs, method.hof_depth, method.generations) == (100, 4, depth, 500)
    coevolution = method.coevolution(30, np.random.default_rng(4))
    assert coevolution.config.hof_depth == depth and coevolution.config.n_generations == 500
    ga = coevolution.ga_a
    genomes = ga.ask()
    fitness = np.random.default_rng(5).random(100)
    ga.tell(fitness)
    elites = genomes[np.argsort(-fitness)[:5]]
    population = ga.ask()
    assert population.shape == (100, 30)
    np.testing.assert_array_equal(population[:5], elites)
    for e in range(5):  # 19 mutants of each elite, w += 0.05 N(0, 1) on every synapse
        block = population[5 + 19 * e : 5 + 19 * (e + 1)]
        step = block - elites[e]
        assert (step != 0).all() and np.abs(step).max() < 0.05 * 6
        assert 0.04 < step.std() < 0.06


def test_seed004_paper_plays_4_epochs_a_pairing_and_stops_after_500_generations(monkeypatch):
    played = []

    def pairing(env, policy, rng, first_epoch, epochs):
        played.append(epochs)
        if epochs != 4 or len(played) > 500 * 200:
            raise AssertionError(f"{epochs} epochs a pairing, pairing {len(played)}")
        return 0.5, 0.5

    monkeypatch.setattr(harness_methods, "play_pairing", pairing)
    task = get_task("hunt-v0")
    method = make_method("coevolution-seed004-paper")
    method.train(task, LearningCostMonitor(task, budget=10**9), 0)  # returns by itself
    assert set(played) == {4}
    assert len(played) == 500 * (100 + 100)  # depth 1: each side's 100 against one champion


@pytest.mark.parametrize("name, reach, pressure", [("rankga-seed000-paper", 50.0, 35.0),
                                                   ("rankga-seed000-paper-decimal", 5.0, 3.5)])
def test_seed000_paper_reads_table3_and_stops_after_40_generations(monkeypatch, name, reach, pressure):
    method = make_method(name)
    config = method.make_algorithm(10, np.random.default_rng(0)).config
    assert (config.reach, config.selective_pressure, config.pop_size, config.crossover_rate) == (reach, pressure, 80, 1.0)
    assert method.setup.cars_per_race == 8
    races = []

    def race(env, network, group, seed):
        if not races:
            env.reset(seed=seed)  # the track the race length is read from
        races.append(len(group))
        if len(races) > 10 * 81:
            raise AssertionError("the RankGA did not stop after 40 generations")
        return np.arange(len(group), dtype=float), np.ones(len(group))

    monkeypatch.setattr(method, "race", race)
    task = get_task("race-cars-per-race-v0")
    method.train(task, LearningCostMonitor(task, budget=10**9), 0)
    assert sum(races) == 80 * (1 + 2 * 40)  # Table 3: 6 400 simulations (6 480 with the initial population)


def test_rankga_seed000_keeps_the_decimal_reading_and_runs_until_stopped():
    config = make_method("rankga-seed000").make_algorithm(10, np.random.default_rng(0)).config
    assert (config.reach, config.selective_pressure) == (5.0, 3.5)
    assert make_method("rankga-seed000").generations is None


def test_the_new_ga_options_refuse_bad_values():
    with pytest.raises(ValueError, match="presel_fixed"):
        GA(4, np.random.default_rng(0), GAConfig(presel_fixed=True))
    with pytest.raises(ValueError, match="mutable"):
        GA(4, np.random.default_rng(0), GAConfig(mutable=(2, 9)))


def test_the_paper_ga_options_survive_a_checkpoint(tmp_path):
    from baselines.evolution.base import load_checkpoint, save_checkpoint

    method = make_method("ga-seed001-pnn-paper")
    ga = _ga(method, method.make_network().n_params)
    ga.tell(np.random.default_rng(6).random(len(ga.ask())))
    save_checkpoint(tmp_path / "ga.npz", ga.state_dict())
    restored = GA(ga.n_params, np.random.default_rng(99))
    restored.load_state_dict(load_checkpoint(tmp_path / "ga.npz"))
    assert restored.config.mutable == (0, 20)
    np.testing.assert_array_equal(restored.ask(), ga.ask())
