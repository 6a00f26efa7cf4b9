"""A scripted-episode harness for the attempts cost rule: the i-th car episode to start is
driven by scripted policy i, however many cars run at once and however slots restart.

Ghost cars (race-clean-laps-v0 has ``car_collisions=False``) make the episodes independent:
what policy i does is the same in every grid slot, so a run's charged attempts must be the
same for every way of running the episodes. Every driver numbers episodes as the monitor
does: in the order they start, ties by slot (agent order, car index).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.bbr.race import RaceBBR
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task

CHOICES = dict(sensors="lasers7", action_type="continuous")
MAX_STEPS = 1000  # a parked car is truncated after 50 s; the BBR laps in 41-46 s from any slot
BBR = RaceBBR("lasers7", "continuous")


def crash(obs: np.ndarray) -> np.ndarray:
    return np.array([1.0, 1.0, 0.0])  # full left lock, full throttle: into the wall


def park(obs: np.ndarray) -> np.ndarray:
    return np.zeros(3)  # never moves: stalls, else is truncated at the time limit


def lap(obs: np.ndarray) -> np.ndarray:
    return BBR.act(obs[None])[0]  # one clean lap: the success


def crawl(obs: np.ndarray) -> np.ndarray:
    action = BBR.act(obs[None])[0]
    return np.array([action[0], min(action[1], 0.03), action[2]])  # on the track, too slow to lap in time


# policy i drives the i-th episode to start; later episodes crash
SCRIPT = (crash, park, crash, crash, park, crash, lap)
WINNER = SCRIPT.index(lap)


def policy(number: int, script=SCRIPT):
    return script[number] if number < len(script) else crash


def scripted_task(**env_kwargs):
    """race-clean-laps-v0 with one clean lap as the target, charged by the attempts rule."""
    task = get_task("race-clean-laps-v0", target=1)
    return dataclasses.replace(task, cost_rule="attempts",
                               env_kwargs={**task.env_kwargs, "max_steps": MAX_STEPS, **env_kwargs})


def run_envs(task, n_cars: int, script=SCRIPT, cost_budget=None) -> dict:
    """Races of ``n_cars`` in one monitored race_v0, the whole race restarted when it ends."""
    monitor = LearningCostMonitor(task, cost_budget=cost_budget)  # the task's budget
    env = monitor.make_env(n_cars=n_cars, **CHOICES)
    started = 0
    try:
        while True:
            observations, _ = env.reset(seed=started)
            drivers = {agent: policy(started + slot, script) for slot, agent in enumerate(env.agents)}
            started += n_cars
            while env.agents:
                observations, *_ = env.step({agent: drivers[agent](observations[agent]) for agent in env.agents})
    except TrainingStopped:
        return monitor.summary()


def run_batch(task, n_races: int, n_cars: int, restart: str, script=SCRIPT, cost_budget=None) -> dict:
    """``n_races`` races of ``n_cars`` in one monitored batch; ``restart="race"``: a race
    restarts when all its cars have ended, ``"car"``: each car restarts as soon as it ends
    (``reset_cars``). A car still racing at the time limit is truncated: reset."""
    monitor = LearningCostMonitor(task, cost_budget=cost_budget)  # the task's budget
    batch = monitor.make_race_batch(n_races, n_cars=n_cars, **CHOICES)
    rng = np.random.default_rng(0)
    drivers: list = [None] * batch.n
    started = 0

    def assign(cars) -> None:  # the cars whose episode starts at the next step, in car order
        nonlocal started
        for car in cars:
            drivers[car] = policy(started, script)
            started += 1

    batch.reset(rng)
    assign(range(batch.n))
    try:
        while True:
            observations = batch.observe()
            controls = np.zeros((batch.n, 4))
            for car in np.flatnonzero(batch.alive):
                controls[car, :3] = drivers[car](observations[car])
            batch.step(controls)
            ended = ~batch.alive | (batch.car_steps >= MAX_STEPS)  # crashed, finished, stalled or timed out
            if restart == "car":
                cars = np.flatnonzero(ended)
                if cars.size:
                    batch.reset_cars(cars, rng)
                    assign(cars)
                continue
            races = [race for race in range(n_races) if ended[batch.race == race].all()]
            if races:
                batch.reset_races(races, rng)
                assign(np.flatnonzero(np.isin(batch.race, races)))
    except TrainingStopped:
        return monitor.summary()
