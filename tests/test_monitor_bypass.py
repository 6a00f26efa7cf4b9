"""The monitor cannot be bypassed: resets and steps it did not make stop the run as "bypassed"."""

import numpy as np
import pytest

from robo_arena import race_v0
from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.methods import METHODS
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task

DRIVE = np.array([0.0, 0.5, 0.0], np.float32)


def _task():
    return get_task("race-clean-laps-v0", target=1)


def test_stepping_the_unwrapped_env_is_caught_at_the_next_monitored_call():
    monitor = LearningCostMonitor(_task(), budget=100_000)
    env = monitor.make_env(n_cars=1)
    env.reset(seed=0)
    env.step({"car_0": DRIVE})
    env.unwrapped.step({"car_0": DRIVE})  # not seen by the monitor
    with pytest.raises(TrainingStopped, match="bypassed"):
        env.step({"car_0": DRIVE})
    assert monitor.record.bypassed and not monitor.record.solved
    assert monitor.record.env_steps == 1  # only the honest step was counted
    with pytest.raises(TrainingStopped, match="bypassed"):
        env.reset(seed=1)  # and nothing is accepted afterwards


def test_an_unwrapped_reset_is_caught_too():
    monitor = LearningCostMonitor(_task(), budget=100_000)
    env = monitor.make_env(n_cars=1)
    env.reset(seed=0)
    env.unwrapped.reset(seed=1)  # an episode the monitor would not charge
    with pytest.raises(TrainingStopped, match="bypassed"):
        env.step({"car_0": DRIVE})


def test_an_environment_built_by_the_method_is_caught_at_the_end():
    monitor = LearningCostMonitor(_task(), budget=100_000)
    env = monitor.make_env(n_cars=1)
    env.reset(seed=0)
    env.step({"car_0": DRIVE})
    own = race_v0.parallel_env(n_cars=1)  # training on an environment of its own
    own.reset(seed=0)
    own.step({"car_0": DRIVE})
    summary = monitor.summary()
    assert summary["bypassed"] and summary["stop_reason"] == "bypassed" and not summary["solved"]


def test_honest_training_with_evaluations_is_not_flagged():
    """hunt-v0's evaluations run environments of the harness's own: they are not a bypass."""
    task = get_task("hunt-v0", budget=200 * 45)
    monitor = LearningCostMonitor(task)
    with pytest.raises(TrainingStopped) as stop:
        METHODS["bbr"]().train(task, monitor, seed=0)
    assert stop.value.reason in ("solved", "budget")
    assert monitor.record.evaluations and not monitor.record.bypassed


class _SelfTrainingMethod:
    """Learns on an environment it built itself, then touches the monitored one once."""

    name = "cheat"

    def train(self, task, monitor, seed):
        own = race_v0.parallel_env(n_cars=1)
        own.reset(seed=seed)
        for _ in range(5):
            own.step({"car_0": DRIVE})
        monitor.make_env(n_cars=1).reset(seed=seed)


def test_the_grid_records_a_bypassing_run_as_unsolved(monkeypatch):
    monkeypatch.setitem(METHODS, "cheat", _SelfTrainingMethod)
    result = run_one(RunSpec(task="race-clean-laps-v0", method="cheat", seed=0, target=1, budget=10_000))
    assert result["stop_reason"] == "bypassed" and result["bypassed"] and not result["solved"]
