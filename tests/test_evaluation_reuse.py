"""A controller key: while the method's controller (and its environment choices) stay the same, the
monitor records the previous evaluation's score again instead of replaying the task's fixed
evaluation epochs, and the run's record is exactly the one a run without the key writes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import baselines.registration  # noqa: F401  (registers the methods)
import robo_arena.bench.evaluation as evaluation
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.registry import make_method
from robo_arena.bench.tasks import get_task

PLAYED = []  # the controller value of every evaluation the scripted evaluator ran


def scripted_evaluation(task, controller, epochs: int, seed: int) -> float:
    PLAYED.append(controller.value)
    return controller.value / 10


class Constant:
    def __init__(self, value: int):
        self.value = value


def scripted_task():
    task = get_task("phototaxis-v0")
    spec = {**task.evaluation, "every": 1, "function": f"{__name__}:scripted_evaluation"}
    return dataclasses.replace(task, evaluation=spec, target=2.0)  # never reached: every evaluation is recorded


def train(values, key: bool, choices=None):
    """One evaluation per training episode; the controller's value at episode i is values[i]."""
    PLAYED.clear()
    monitor = LearningCostMonitor(scripted_task(), budget=10**6)
    current = {"value": values[0]}
    monitor.register_controller(lambda: Constant(current["value"]),
                                key=(lambda: current["value"]) if key else None)
    env = monitor.make_env()
    for episode, value in enumerate(values):
        if choices and episode in choices:
            env = monitor.make_env(**choices[episode])
        current["value"] = value
        env.reset(seed=episode)  # the evaluation due before this episode sees `value`
    return monitor.record.evaluations, list(PLAYED)


def test_an_unchanged_key_reuses_the_score_and_the_record_is_the_same():
    values = [1, 1, 1, 2, 2, 1, 3, 3, 3]
    with_key, played = train(values, key=True)
    without_key, played_all = train(values, key=False)
    assert with_key == without_key  # the record does not depend on the key
    assert [e[3] for e in with_key] == [v / 10 for v in values[1:]]
    assert played_all == values[1:]  # without a key every evaluation is played
    assert played == [1, 2, 1, 3]  # with it, only those whose controller changed


def test_new_environment_choices_are_evaluated_again():
    _, played = train([1, 1, 1, 1], key=True, choices={2: {"action_type": "wheels"}})
    assert played == [1, 1]  # the key is the same, the environment the method chose is not


def test_a_key_must_be_callable():
    monitor = LearningCostMonitor(scripted_task(), budget=10**6)
    with pytest.raises(TypeError, match="key must be a zero-argument callable or None"):
        monitor.register_controller(lambda: Constant(1), key=b"genome")


def run_coevolution(monkeypatch, use_key: bool):
    """coevolution-seed004 on hunt-v1 for 60,000 agent-steps: the record and how many evaluations
    were played."""
    played = []
    real = evaluation.evaluator

    def counting(task):
        function = real(task)
        return lambda *args: played.append(1) or function(*args)

    monkeypatch.setattr(evaluation, "evaluator", counting)
    if not use_key:
        original = LearningCostMonitor.register_controller
        monkeypatch.setattr(LearningCostMonitor, "register_controller",
                            lambda self, source, key=None: original(self, source))
    task = get_task("hunt-v1")
    monitor = LearningCostMonitor(task, budget=60_000)
    with pytest.raises(TrainingStopped):
        make_method("coevolution-seed004").train(task, monitor, 3)
    monkeypatch.undo()
    record = monitor.summary()
    return {k: v for k, v in record.items() if "time" not in k}, len(played)


def test_coevolution_records_are_the_same_with_the_champion_key(monkeypatch):
    keyed, played_keyed = run_coevolution(monkeypatch, use_key=True)
    plain, played_plain = run_coevolution(monkeypatch, use_key=False)
    assert keyed == plain
    assert played_plain == len(plain["evaluations"]) > 3
    # a generation (2 x 20 pairings x 2 epochs = 80 episodes) outlasts an evaluation period (50)
    assert played_keyed < played_plain
    assert np.isfinite([e[3] for e in keyed["evaluations"]]).all()
