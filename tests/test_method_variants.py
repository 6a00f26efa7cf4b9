"""The method variants behind the results page's findings apply the configuration they name."""

import numpy as np
import pytest

from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.methods import make_method
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task


def _algorithm_of(method, n_params=20):
    from baselines.evolution import GA

    return GA.preset(method.preset, n_params, np.random.default_rng(0), **method.overrides)


def test_seed003_five_cars_a_generation_races_five_cars():
    five, ten = make_method("ga-seed003-c5"), make_method("ga-seed003")
    assert (five.setup.cars_per_race, ten.setup.cars_per_race) == (5, 10)
    rng = np.random.default_rng(0)
    assert five.make_algorithm(30, rng).ask().shape == (5, 30)
    assert ten.make_algorithm(30, rng).ask().shape == (10, 30)
    result = run_one(RunSpec("race-clean-laps-v0", "ga-seed003-c5", 0, budget=3000, target=1))
    assert result["stop_reason"] == "budget" and result["cost"] > 0  # its crashes are charged


@pytest.mark.parametrize(
    "name, init_mode, scale",
    [("ga-seed001-trnn", "presel", 0.25), ("ga-seed001-trnn-total", "presel", 2.0),
     ("ga-seed001-trnn-random", "uniform", 0.25), ("ga-seed001-trnn-random-total", "uniform", 2.0)],
)
def test_seed001_grid_cells(name, init_mode, scale):
    method = make_method(name)
    config = _algorithm_of(method).config
    assert (config.init_mode, config.mutation_scale, config.pop_size, config.mutation_rate) == (init_mode, scale, 30, 0.5)
    if init_mode == "uniform":  # RANDOM-INIT: U[-2, 2]
        genomes = _algorithm_of(method).ask()
        assert genomes.min() < -1.5 and genomes.max() > 1.5 and np.abs(genomes).max() <= 2.0


@pytest.mark.parametrize("name, light, n_inputs", [("ga-seed004", False, 18), ("ga-seed004-light", True, 26),
                                                   ("ga-seed004-modular", True, 26)])
def test_seed004_setups_train_on_what_they_name(name, light, n_inputs):
    task = get_task("hunt-v0")
    monitor = LearningCostMonitor(task, budget=21 * 400)
    method = make_method(name)
    with pytest.raises(TrainingStopped):
        method.train(task, monitor, 0)
    assert monitor.env_choices.get("light_sensors", False) is light
    assert monitor.record.evaluations  # the best genome was offered and judged
    robot = monitor._controller_source()
    robot.reset(1)
    wheels = robot.act(np.zeros((1, n_inputs)))
    assert wheels.shape == (1, 2)
    network = robot.network
    assert type(network).__name__ == ("ModularRecurrent" if name.endswith("modular") else "Recurrent")
