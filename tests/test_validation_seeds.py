"""Validation vs test seeds: success is judged on validation seeds during training; the
controller that reaches the target is played once on held-out test seeds that no training
episode may use, and a run's reported score is the test score (cost_rule "attempts")."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import TASKS, get_task
from robo_arena.errors import UserError

VALIDATION_SCORE, TEST_SCORE = 1.0, 0.85
PLAYED = []  # (epochs, first seed) of every evaluation the scripted evaluator ran


def scripted_evaluation(task, controller, epochs: int, seed: int) -> float:
    """A perfect score on the validation seeds, a lower one on the test seeds."""
    PLAYED.append((epochs, seed))
    return TEST_SCORE if seed == task.evaluation["test_seed"] else VALIDATION_SCORE


def scripted_task(cost_rule: str, target: float = 0.9):
    task = get_task("phototaxis-v0")
    evaluation = {**task.evaluation, "every": 2, "function": f"{__name__}:scripted_evaluation"}
    return dataclasses.replace(task, evaluation=evaluation, cost_rule=cost_rule, target=target)


def train_until_stopped(monitor) -> None:
    env = monitor.make_env()
    monitor.register_controller(lambda: (lambda observations: {a: np.zeros(1, np.float32) for a in observations}))
    rng = np.random.default_rng(0)
    with pytest.raises(TrainingStopped):
        while True:
            observations, _ = env.reset(seed=int(rng.integers(1000)))
            while env.agents:
                observations, *_ = env.step({a: np.zeros(1, np.float32) for a in env.agents})


@pytest.mark.parametrize("task_id", [task_id for task_id, task in TASKS.items() if task.evaluation])
def test_a_method_never_resets_on_a_test_seed(task_id):
    task = get_task(task_id)
    monitor = LearningCostMonitor(task)
    env = monitor.make_env()
    first, epochs = task.evaluation["test_seed"], task.evaluation["epochs"]
    for seed in (first, first + epochs - 1):
        with pytest.raises(UserError, match=f"seed={seed} is one of task {task_id}'s held-out test seeds"):
            env.reset(seed=seed)
    assert monitor.record.episodes == 0  # refused before anything ran
    env.reset(seed=first + epochs)  # the seed after the test seeds is a training seed like any other
    assert monitor.record.episodes == 1
    assert not set(range(first, first + epochs)) & set(range(task.evaluation["seed"], task.evaluation["seed"] + epochs))


def test_the_reported_score_is_the_test_score():
    PLAYED.clear()
    task = scripted_task("attempts", target=0.8)
    monitor = LearningCostMonitor(task, budget=10**6)
    train_until_stopped(monitor)
    record = monitor.summary()
    assert record["solved"] and record["stop_reason"] == "solved"
    assert (record["validation_score"], record["test_score"], record["score"]) == (VALIDATION_SCORE, TEST_SCORE, TEST_SCORE)
    assert PLAYED == [(20, 20_000), (20, task.evaluation["test_seed"])]  # validation once, then the test once
    assert record["attempts"] == record["cost"] == 2  # the two training episodes before the evaluation


def test_a_validation_success_the_test_seeds_do_not_confirm_is_not_solved():
    task = scripted_task("attempts", target=0.9)  # 1.0 on validation, 0.85 on test
    monitor = LearningCostMonitor(task, budget=10**6)
    train_until_stopped(monitor)
    record = monitor.summary()
    assert not record["solved"] and record["stop_reason"] == "test_failed"
    assert record["score"] == TEST_SCORE and record["cost_at_success"] is None


def test_a_v0_task_is_solved_by_validation_as_before_and_records_the_test_score():
    task = scripted_task("v0", target=0.9)
    monitor = LearningCostMonitor(task, budget=10**6)
    train_until_stopped(monitor)
    record = monitor.summary()
    assert record["solved"] and record["cost_at_success"] == 2 and record["best_progress"] == VALIDATION_SCORE
    assert record["test_score"] == TEST_SCORE


def test_a_numpy_test_seed_is_refused_too():
    task = get_task("hunt-v0")
    env = LearningCostMonitor(task).make_env()
    with pytest.raises(UserError, match="held-out test seeds"):
        env.reset(seed=np.int64(task.evaluation["test_seed"] + 1))
