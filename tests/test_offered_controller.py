"""The GA methods offer the current generation's re-scored elite, not a genome that was lucky
once (baselines/harness_methods.py: rescored_elite)."""

from __future__ import annotations

import numpy as np
import pytest

import baselines.harness_methods as harness_methods
from baselines.evolution import GA
from robo_arena.bench.methods import make_method
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task


class LuckyFirstGenome:
    """A scripted fitness: the very first genome scores 100 once (luck) and 0 ever after; every
    other genome always scores exp(mean of its genes), so a generation's elite is well defined."""

    def __init__(self):
        self.lucky = None

    def __call__(self, genome: np.ndarray) -> float:
        if self.lucky is None:
            self.lucky = genome.copy()
            return 100.0
        return 0.0 if np.array_equal(genome, self.lucky) else float(np.exp(genome.mean()))


def run_two_generations(monkeypatch, task_id: str, method_name: str, fitness: LuckyFirstGenome):
    """Train until the third ``ask``: (the offered controller's genome then, the genomes of
    the second generation)."""
    generations = []
    ask = GA.ask

    def counting_ask(self):
        if len(generations) == 2:
            raise TrainingStopped("test")  # the offer stands as the second generation left it
        generations.append(ask(self))
        return generations[-1]

    monkeypatch.setattr(GA, "ask", counting_ask)
    monitor = LearningCostMonitor(get_task(task_id), budget=10**9)
    with pytest.raises(TrainingStopped):
        make_method(method_name).train(monitor.task, monitor, 0)
    return monitor._controller_source().genome, generations[1]


def test_the_episode_ga_offers_the_current_elite(monkeypatch):
    fitness = LuckyFirstGenome()
    monkeypatch.setattr(harness_methods.EpisodeGAMethod, "_episode",
                        staticmethod(lambda env, driver, seed, options: fitness(driver.genome)))
    offered, second = run_two_generations(monkeypatch, "phototaxis-v0", "ga-seed001-trnn", fitness)
    assert any(np.array_equal(genome, fitness.lucky) for genome in second)  # the elite was kept ...
    assert not np.array_equal(offered, fitness.lucky)  # ... but is not offered once it scores 0
    best = max(second, key=fitness)
    np.testing.assert_array_equal(offered, best)


def test_the_hunt_ga_offers_the_current_elite(monkeypatch):
    fitness = LuckyFirstGenome()

    def scripted_pairing(env, policy, rng, first_epoch, epochs):
        robot = policy.teams[0][0]  # hunt-v0: the predator is the genome
        return fitness(robot.genome), 0.0

    monkeypatch.setattr(harness_methods, "play_pairing", scripted_pairing)
    offered, second = run_two_generations(monkeypatch, "hunt-v0", "ga-seed004", fitness)
    assert not np.array_equal(offered, fitness.lucky)
    np.testing.assert_array_equal(offered, max(second, key=fitness))


def test_rescored_elite_picks_the_best_mean_among_the_best_single_scores():
    genomes = np.arange(5.0)[:, None]
    fitness = np.array([1.0, 5.0, 4.0, 3.0, 9.0])  # candidates: genomes 4, 1, 2
    rescores = {4.0: 0.1, 1.0: 0.7, 2.0: 0.9, 3.0: 10.0}  # genome 3 is not a candidate
    offered = harness_methods.rescored_elite(genomes, fitness, lambda g: rescores[float(g[0])])
    assert offered.tolist() == [2.0]
