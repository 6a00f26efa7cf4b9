"""The monitor counts races batched in one simulation as it counts one race_v0 per race."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from baselines.ppo.race_vec_env import RaceVecEnv
from baselines.ppo.vec_env import ParallelEnvVecEnv
from robo_arena import race_v0
from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task

CHOICES = dict(n_cars=8, sensors="lasers7", action_type="discrete", reward="progress")
FIGURES = ("cost", "env_steps", "agent_steps", "episodes", "best_progress", "stop_reason")


def short_race_task(max_steps: int = 150, target: int = 100):
    """race-clean-laps-v0 with races cut at ``max_steps`` (so they end and restart in a test)."""
    task = get_task("race-clean-laps-v0", target=target)
    return dataclasses.replace(task, env_kwargs={**task.env_kwargs, "max_steps": max_steps})


def drive(venv, steps: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    venv.seed(5)
    venv.reset()
    for _ in range(steps):
        venv.step_async(np.stack([rng.integers(3, size=venv.num_envs),
                                  rng.choice(3, p=[0.1, 0.8, 0.1], size=venv.num_envs)], axis=1))
        venv.step_wait()


def test_a_batch_of_one_race_is_charged_as_its_race_v0():
    """One race per batch is bit-identical to race_v0, so the two monitors' figures are equal:
    cars destroyed, env steps, agent-steps, episodes (restarts after crashes and time limits)."""
    task = short_race_task()
    per_env = LearningCostMonitor(task, budget=10**6)  # one monitor at a time: each sees the other's calls
    drive(ParallelEnvVecEnv([lambda: per_env.make_env(**CHOICES)]), 700)
    a = per_env.summary()
    batched = LearningCostMonitor(task, budget=10**6)
    drive(RaceVecEnv(simulation=batched.make_race_batch(1, **CHOICES), n_races=1), 700)
    b = batched.summary()
    assert a["cost"] > 8 and a["episodes"] >= 4  # crashes and restarts happened
    assert {k: a[k] for k in FIGURES} == {k: b[k] for k in FIGURES}
    assert not a["bypassed"] and not b["bypassed"]


def test_a_batch_charges_every_race_and_stops_at_the_budget():
    task = short_race_task()
    monitor = LearningCostMonitor(task, budget=20_000)
    venv = RaceVecEnv(simulation=monitor.make_race_batch(6, **CHOICES), n_races=4, spare_races=2)
    with pytest.raises(TrainingStopped, match="budget"):
        drive(venv, 10**6)
    record = monitor.record
    assert 20_000 <= record.agent_steps < 20_000 + 6 * 8  # the step that spends the budget counts whole
    assert record.cost > 0 and record.episodes > 4  # spare races started
    assert record.env_steps * 8 >= record.agent_steps  # one env step per racing race and step
    with pytest.raises(TrainingStopped):
        venv.step_async(np.zeros((venv.num_envs, 2), np.int64))
        venv.step_wait()


def test_a_lap_in_a_batch_solves_the_task():
    from baselines.bbr.race import RaceBBR

    monitor = LearningCostMonitor(short_race_task(max_steps=2000, target=1), budget=10**6)
    batch = monitor.make_race_batch(3, n_cars=1, sensors="lasers7", action_type="continuous")
    driver = RaceBBR("lasers7", "continuous")
    batch.reset(np.random.default_rng(0))
    with pytest.raises(TrainingStopped, match="solved"):
        for _ in range(2000):
            batch.step(np.c_[driver.act(batch.observe()), np.zeros(3)])
    record = monitor.record
    assert record.solved and record.best_progress == 1 and record.cost == 0 and record.episodes == 3
    assert record.env_steps == 3 * record.agent_steps // 3 < 3 * 2000


def test_racing_the_simulation_behind_the_monitor_is_a_bypass():
    monitor = LearningCostMonitor(short_race_task(), budget=10**6)
    batch = monitor.make_race_batch(2, **CHOICES)
    batch.reset(np.random.default_rng(0))
    batch.step(np.zeros((batch.n, 4)))
    assert not monitor.record.bypassed
    batch._sim.step(np.zeros((batch.n, 4)))  # the simulation itself, not the monitor's batch
    with pytest.raises(TrainingStopped, match="bypassed"):
        batch.step(np.zeros((batch.n, 4)))
    other = LearningCostMonitor(short_race_task(), budget=10**6)
    other.make_race_batch(1, **CHOICES)
    mine = race_v0.batch_env(1, **{**short_race_task().env_kwargs, **CHOICES})  # a batch of its own
    mine.reset(np.random.default_rng(0))
    assert other.summary()["bypassed"]


def test_unsupported_tasks_are_refused():
    with pytest.raises(ValueError, match="not a race task"):
        LearningCostMonitor(get_task("hunt-v0")).make_race_batch(2)
    with pytest.raises(ValueError, match="success 'finished'"):
        LearningCostMonitor(get_task("race-cars-per-race-v0")).make_race_batch(2)
    # refused by the method registry before the run, naming the tasks ppo-batched fits
    with pytest.raises(ValueError, match="method 'ppo-batched' does not train on task hunt-v0 .*fits: race-clean-laps-v0;"):
        run_one(RunSpec("hunt-v0", "ppo-batched", 0, budget=1000))


def test_ppo_batched_trains_through_the_monitor():
    result = run_one(RunSpec("race-clean-laps-v0", "ppo-batched", 0, budget=30_000, target=1))
    assert result["stop_reason"] == "budget" and result["agent_steps"] >= 30_000 and not result["bypassed"]
    assert result["cost"] > 0  # an untrained policy crashes, and every crash is charged
    again = run_one(RunSpec("race-clean-laps-v0", "ppo-batched", 0, budget=30_000, target=1))
    assert (again["cost"], again["env_steps"], again["curve"]) == (result["cost"], result["env_steps"], result["curve"])


def test_tasks_dispatch_on_what_the_environment_declares():
    """Task.env_name is the environment's own metadata name; Task.batched says its module has a
    batch_env, and make_batch checks a method's choices as make_env does."""
    race, hunt = get_task("race-clean-laps-v0"), get_task("hunt-v0")
    assert (race.env_name, hunt.env_name) == ("race_v0", "predator_prey_v0")
    assert race.batched and not hunt.batched
    batch = race.make_batch(3, **CHOICES)
    assert batch.n == 3 * 8 and batch.env.config == race.make_env(**CHOICES).unwrapped.config
    with pytest.raises(ValueError, match="not tunable"):
        race.make_batch(2, track="oval")
    with pytest.raises(ValueError, match="has no batch_env"):
        hunt.make_batch(2)
