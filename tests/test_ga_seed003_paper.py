"""ga-seed003-paper applies seed 003's operators (§3.3, §3.5.1): the two longest survivors are
the parents, ONE crossover child is replicated k times and mutated by U(0, 1) replacement with
probability p, no elite; and each ablation switches exactly one of them."""

from __future__ import annotations

import numpy as np
import pytest

import baselines.ga_seed003_paper as paper
from baselines.evolution.kth_ga import KthGA, KthGAConfig, mutation_probability
from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.registry import make_method
from robo_arena.bench.tasks import get_task
from robo_arena.errors import UserError

N = 4672  # 7-64-64-2 without bias units: 7*64 + 64*64 + 64*2


def _told(config=KthGAConfig(), survival=(5, 9, 1, 9, 3, 2, 8, 7, 0, 4), tiebreak=None, laps=None, seed=0):
    ga = KthGA(N, np.random.default_rng(seed), config)
    before = ga.ask()
    ga.tell(np.array(survival, float), tiebreak, laps)
    return ga, before


def test_parents_are_the_two_longest_survivors_ties_by_tiebreak_then_slot():
    ga, before = _told()  # cars 1 and 3 survived 9 steps: slot order
    np.testing.assert_array_equal(ga.parents, before[[1, 3]])
    tiebreak = np.zeros(10)
    tiebreak[3] = 1.0  # car 3 got further
    ga, before = _told(tiebreak=tiebreak)
    np.testing.assert_array_equal(ga.parents, before[[3, 1]])


def test_one_crossover_child_replicated_k_times_and_mutated():
    ga, before = _told(KthGAConfig(p_max=0.0, p_min=0.0))  # no mutation: the bare replicated child
    children = ga.ask()
    assert children.shape == (10, N)
    assert (children == children[0]).all()  # one child, ten copies
    father, mother = before[1], before[3]
    assert np.all((children[0] == father) | (children[0] == mother))
    share = np.mean(children[0] == father)
    assert 0.45 < share < 0.55  # even odds per weight

    ga, _ = _told(seed=1)  # p = 0.05: the copies differ only where a weight was replaced
    children = ga.ask()
    counts = (children[:, None, :] == children[None, :, :]).sum(axis=1)  # copies sharing each value
    consensus = children[counts.argmax(axis=0), np.arange(N)]  # the child's value: most copies hold it
    assert np.all((consensus == ga.parents[0]) | (consensus == ga.parents[1]))
    replaced = children != consensus
    assert 0.03 < replaced.mean() < 0.07
    assert (children[replaced] >= 0.0).all() and (children[replaced] < 1.0).all()  # RandomFloat(0 to 1)


def test_no_elite_and_the_elite_ablation_keeps_the_parents():
    ga, before = _told()
    for genome in ga.ask():
        assert not (genome == before[1]).all() and not (genome == before[3]).all()
    ga, before = _told(KthGAConfig(n_elite=2))
    np.testing.assert_array_equal(ga.ask()[:2], before[[1, 3]])


def test_crossover_each_draws_a_fresh_child_for_every_car():
    ga, _ = _told(KthGAConfig(children="each", p_max=0.0, p_min=0.0))
    children = ga.ask()
    assert len({child.tobytes() for child in children}) == 10


def test_mutation_reading_and_range():
    ga, _ = _told(KthGAConfig(compare="literal"))  # the pseudocode's p < RandomFloat: 1 - p replaced
    children = ga.ask()
    assert ((children >= 0) & (children < 1)).mean() > 0.94
    ga, _ = _told(KthGAConfig(replace_low=-1.0), seed=2)
    assert (ga.ask() < 0).mean() > 0.2  # U(-1, 1) draws (and the U(-1, 1) initial weights kept)


def test_p_is_lowered_as_the_best_car_laps_more():
    config = KthGAConfig()
    assert [mutation_probability(config, laps) for laps in (0, 1, 2)] == [0.05, 0.025, 0.0125]
    assert mutation_probability(config, 60) == config.p_min
    laps = np.zeros(10, int)
    laps[1] = 2  # the longest survivor's laps set p
    ga, _ = _told(laps=laps)
    assert ga.p == 0.0125
    fixed = paper.setup_of("ga-seed003-paper+fixed-p").ga
    assert mutation_probability(fixed, 5) == 0.05


def test_bad_configurations_are_refused():
    with pytest.raises(UserError, match="n_elite=3"):
        KthGAConfig(n_elite=3)
    with pytest.raises(UserError, match="compare='both'"):
        KthGAConfig(compare="both")
    with pytest.raises(UserError, match="p_min=0.1, p_max=0.05"):
        KthGAConfig(p_min=0.1)
    with pytest.raises(ValueError, match="one value per car"):
        KthGA(N, np.random.default_rng(0)).tell(np.zeros(5))


def test_each_ablation_switches_one_deviation():
    base = paper.setup_of("ga-seed003-paper")
    assert base.fitness == "survival" and not base.bias and base.ga == KthGAConfig()
    assert base.ga.cars == 10 and base.ga.n_elite == 0 and base.ga.children == "one"
    assert (base.ga.replace_low, base.ga.replace_high, base.ga.compare) == (0.0, 1.0, "prose")
    for name in paper.ABLATIONS:
        variant = paper.setup_of(name)
        changed = [f for f in ("fitness", "bias") if getattr(variant, f) != getattr(base, f)]
        changed += [f for f in KthGAConfig.__dataclass_fields__ if getattr(variant.ga, f) != getattr(base.ga, f)]
        assert len(changed) == 1, (name, changed)
        assert make_method(name).name == name
    assert paper.PaperGAMethod(base).network().n_params == N
    assert paper.PaperGAMethod(paper.setup_of("ga-seed003-paper+bias")).network().n_params == 8 * 64 + 65 * 64 + 65 * 2


class _Recording(KthGA):
    """KthGA that keeps what it was asked and told."""

    log: list = []

    def ask(self):
        genomes = super().ask()
        _Recording.log.append(("ask", genomes))
        return genomes

    def tell(self, survival, tiebreak=None, laps=None):
        _Recording.log.append(("tell", np.array(survival), np.array(tiebreak)))
        super().tell(survival, tiebreak, laps)
        _Recording.log.append(("parents", self.parents.copy()))


def test_the_harness_run_races_ten_cars_and_breeds_from_the_two_longest_survivors(monkeypatch):
    monkeypatch.setattr(paper, "KthGA", _Recording)
    _Recording.log = []
    task = get_task("race-clean-laps-v1")
    monitor = LearningCostMonitor(task, budget=6_000)
    method = paper.ga_seed003_paper()
    with pytest.raises(TrainingStopped):
        method.train(task, monitor, 0)
    record = monitor.summary()
    asks = [entry[1] for entry in _Recording.log if entry[0] == "ask"]
    tells = [entry for entry in _Recording.log if entry[0] == "tell"]
    parents = [entry[1] for entry in _Recording.log if entry[0] == "parents"]
    assert len(tells) >= 2 and all(len(genomes) == 10 for genomes in asks)
    for generation, (_, survival, distance) in enumerate(tells):
        assert (survival >= 1).all()  # every car's steps on the track until it was out
        order = np.lexsort((np.arange(10), -distance, -survival))
        np.testing.assert_array_equal(parents[generation], asks[generation][order[:2]])
        history = method.history[generation]
        np.testing.assert_array_equal(history["survival"], survival)
    # every car of every generation started is charged (the run is stopped by its budget)
    assert record["stop_reason"] == "budget" and record["attempts"] == 10 * len(asks)
    # a generation ends when all its cars are out: its steps are the longest survival
    assert record["env_steps"] >= sum(int(t[1].max()) for t in tells)
    assert record["agent_steps"] >= sum(int(t[1].sum()) for t in tells)  # each car stepped its survival


def test_ga_seed003_paper_runs_through_the_harness():
    result = run_one(RunSpec("race-clean-laps-v1", "ga-seed003-paper", 0, budget=20_000, target=1))
    assert result["method"] == "ga-seed003-paper" and result["cost_rule"] == "attempts"
    assert result["cost_name"] == "attempts"
    assert result["solved"] and result["cost"] == result["attempts"] >= 10  # not in the first generation


def test_u01_initial_weights_would_freeze_every_car():
    """Why the first generation is drawn from U(-1, 1): with U(0, 1) weights (the mutation's range)
    and no bias, every output of the sigmoid network over non-negative laser distances is near 1,
    i.e. turn left and decelerate, whatever the lasers read."""
    network = paper.ga_seed003_paper().network()
    rng = np.random.default_rng(0)
    obs = rng.uniform(0.0, 8.0, size=(50, 1, 7))
    outputs, _ = network.act(network.from_genomes(rng.uniform(0.0, 1.0, size=(50, N))), obs)
    assert outputs.min() > 0.99
    outputs, _ = network.act(network.from_genomes(KthGA(N, rng).ask().repeat(5, axis=0)), obs)
    assert (outputs < 0.2).any() and ((outputs > 0.2) & (outputs <= 0.6)).any()  # every command occurs


def test_the_run_ends_censored_after_the_tasks_generations():
    import dataclasses

    task = get_task("race-clean-laps-v1")
    assert task.extra["generations"] == 2_000  # 2,000 generations x 10 cars: the budget in the paper's units
    short = dataclasses.replace(task, extra={**task.extra, "generations": 3})
    monitor = LearningCostMonitor(short)
    method = paper.ga_seed003_paper()
    method.train(short, monitor, 2)  # returns by itself: seed 2 laps in none of its first 3 generations
    record = monitor.summary()
    assert len(method.history) == 3 and not record["solved"] and record["attempts"] == 30


def test_the_five_car_setting_differs_only_in_cars_and_keeps_the_budget_in_cars():
    """ga-seed003-paper-c5 is the paper's other setting (5 cars a generation), not an ablation: only
    the car count differs, and the task's budget of 20,000 cars allows it 4,000 generations."""
    import dataclasses

    base, five = paper.setup_of("ga-seed003-paper"), paper.setup_of("ga-seed003-paper-c5")
    assert five.ga == dataclasses.replace(base.ga, cars=5) and (five.fitness, five.bias) == (base.fitness, base.bias)
    assert make_method("ga-seed003-paper-c5").name == "ga-seed003-paper-c5"
    task = get_task("race-clean-laps-v1")
    assert paper.generations_of(task, 10) == 2_000 and paper.generations_of(task, 5) == 4_000
    short = dataclasses.replace(task, extra={**task.extra, "generations": 3})  # 30 cars
    monitor = LearningCostMonitor(short)
    method = paper.ga_seed003_paper_c5()
    method.train(short, monitor, 2)
    record = monitor.summary()
    assert len(method.history) == 6 and all(len(h["survival"]) == 5 for h in method.history)
    assert not record["solved"] and record["attempts"] == 30
