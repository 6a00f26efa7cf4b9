"""race-cars-per-race-v1 and -v2: seed 000's fixed budget (v1: 3,200 car evaluations; v2: RankGA's
40 generations, 6,480) at every k of Table 4, judged on the final population, with Table 4's
columns in the record."""

import dataclasses
import json

import numpy as np
import pytest

from baselines.harness_methods import rankga_seed000
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import TASKS, _frozen, get_task
from robo_arena.envs.race.heuristic import RaceBBR
from robo_arena.errors import UserError

V1 = "race-cars-per-race-v1"
TABLE4_COLUMNS = ("finishers", "best_time_s", "best_distance_left_km", "best_damage")


def _short(evaluations: int, population: int, max_steps: int = 3600):
    """The task with a smaller budget in evaluations (a short run), everything else as it is."""
    task = get_task(V1)
    return dataclasses.replace(
        task, extra=_frozen({**task.extra, "evaluations": evaluations, "population": population}),
        env_kwargs=_frozen({**task.env_kwargs, "max_steps": max_steps}))


def test_v1_is_seed000s_protocol_and_v0_is_unchanged():
    task = TASKS[V1]
    assert V1 in TASKS
    assert task.extra["evaluations"] == 40 * 80 and task.extra["population"] == 80
    assert task.budget == 40 * 80 * 3600 and task.cost_rule == "attempts"
    assert task.tunable["n_cars"] == (1, 2, 4, 8, 10, 16)
    assert dict(task.env_kwargs) == dict(track="a_speedway", crash="damage", damage_model="torcs",
                                         car_collisions=True, sensors="torcs", max_laps=1, max_steps=3600)
    v0 = TASKS["race-cars-per-race-v0"]
    assert v0.env_kwargs["track"] == "oval" and "damage_model" not in v0.env_kwargs
    assert v0.success == "finished" and v0.cost_rule == "v0" and v0.budget == 10_000_000


@pytest.mark.parametrize("k", [1, 2, 4, 8, 10, 16])
def test_a_short_rankga_run_records_table4_for_every_k(k):
    """Two races' worth of evaluations: the run stops at the budget (not at a finisher) and its
    record holds the final population's Table 4 columns."""
    task = _short(evaluations=2 * k, population=k, max_steps=200)
    monitor = LearningCostMonitor(task)
    with pytest.raises(TrainingStopped):
        rankga_seed000(k).train(task, monitor, seed=0)
    record = monitor.summary()
    assert record["stop_reason"] == "budget" and record["episodes"] == 2 and record["agent_episodes"] == 2 * k
    race = record["race"]
    for column in TABLE4_COLUMNS:
        assert column in race
    assert race["population"] == k and race["cars"] == k and race["run"]["cars"] == 2 * k
    assert race["finishers"] == 0 and race["best_time_s"] is None  # 10 s races: nobody finishes
    assert 0 < race["best_distance_left_km"] <= 1.95 and race["best_damage"] >= 0
    assert race["best_distance_left_km"] == pytest.approx(race["best_distance_left_m"] / 1000)
    assert not record["solved"] and record["cost"] == record["attempts"] == 2 * k  # every evaluation charged


class _FinishThenStand:
    """A scripted method: its first race is driven by the BBR driver (every car finishes), every
    later race's cars stand still until the time limit."""

    def train(self, task, monitor, seed):
        env = monitor.make_env(n_cars=2)
        driver = RaceBBR.for_env(env)
        for race in range(100):
            observations, _ = env.reset(seed=race)
            while env.agents:
                actions = driver({agent: observations[agent] for agent in env.agents})
                if race:
                    actions = {agent: np.zeros(3) for agent in actions}
                observations, *_ = env.step(actions)


def test_the_record_is_the_final_populations_not_the_first_finishers():
    task = _short(evaluations=6, population=4, max_steps=1500)
    monitor = LearningCostMonitor(task)
    with pytest.raises(TrainingStopped, match="budget"):
        _FinishThenStand().train(task, monitor, 0)
    record = monitor.summary()
    assert record["episodes"] == 3  # it raced on after the first race's finishers
    race = record["race"]
    assert race["run"]["finishers"] == 2 and race["run"]["cars"] == 6
    assert race["cars"] == 4 and race["finishers"] == 0  # the last two races: nobody finished
    assert not record["solved"] and record["best_progress"] == 0.0
    assert record["cost"] == record["attempts"] == 6  # not solved: every evaluation is charged


def test_a_final_population_with_finishers_solves_the_run_and_charges_the_attempts_before_the_first():
    task = _short(evaluations=4, population=2, max_steps=1500)

    class _StandThenFinish(_FinishThenStand):
        def train(self, task, monitor, seed):
            env = monitor.make_env(n_cars=2)
            driver = RaceBBR.for_env(env)
            for race in range(100):
                observations, _ = env.reset(seed=race)
                while env.agents:
                    actions = driver({agent: observations[agent] for agent in env.agents})
                    if race == 0:
                        actions = {agent: np.zeros(3) for agent in actions}
                    observations, *_ = env.step(actions)

    monitor = LearningCostMonitor(task)
    with pytest.raises(TrainingStopped):
        _StandThenFinish().train(task, monitor, 0)
    record = monitor.summary()
    race = record["race"]
    assert record["solved"] and record["best_progress"] == 2.0 and race["finishers"] == 2
    assert 55 < race["best_time_s"] < 75 and race["best_distance_left_km"] == 0.0
    assert race["finishers_damage"] == sorted(race["finishers_damage"]) and len(race["finishers_damage"]) == 2
    assert record["cost"] == record["attempts"] == 2  # the two cars of the first race, before the winner


def test_v1_refuses_the_race_batch():
    monitor = LearningCostMonitor(get_task(V1))
    with pytest.raises(UserError, match="counts its budget in evaluations"):
        monitor.make_race_batch(2, n_cars=4)


def test_a_grid_record_of_v1_carries_table4_and_fits_the_schema():
    """The BBR driver on a budget of a few races: the grid's record holds the final population's
    columns (here every car it raced finished) and validates against record_schema.json."""
    from robo_arena.bench.grid import RunSpec, run_one
    from robo_arena.bench.store import record_problem

    result = json.loads(json.dumps(run_one(RunSpec(V1, "bbr", 0, budget=2600))))  # as results.jsonl holds it
    assert record_problem(result) is None  # two 1,244-step laps, then the budget
    race = result["race"]
    assert race["population"] == 80 and race["cars"] == race["finishers"] == 2
    assert 60 < race["best_time_s"] < 65 and race["best_distance_left_km"] == 0.0 and race["best_damage"] == 0.0
    assert result["solved"] and result["cost"] == 0  # the first evaluation finished
    bad = {**result, "race": {**race, "best_damage": -1.0}}
    assert "best_damage" in record_problem(bad)


def test_the_report_says_its_table4_figures_are_the_final_populations(tmp_path):
    """A v1 record's Table 4 figures are its final population's, and the report's table says so;
    a v0 record's are the best car of the whole run."""
    from robo_arena.bench.report import _race_table

    race = {"finishers": 2, "best_time_s": 61.0, "best_distance_left_m": 0.0, "best_damage": 0.0}
    v1 = _race_table([{"method": "bbr", "race": {**race, "population": 80}}])
    v0 = _race_table([{"method": "bbr", "race": race}])
    assert "final population (its last 80 cars" in v1[0]
    assert v0[0] == "Seed 000 Table 4's figures (median over runs of the best car of each run):"


def test_v2_is_v1_with_the_evaluations_of_rankgas_40_generations():
    from baselines.evolution.rankga import RankGAConfig

    v1, v2 = TASKS[V1], TASKS["race-cars-per-race-v2"]
    assert v2.extra["evaluations"] == 80 * (1 + 2 * 40) == 6480 and v2.budget == 6480 * 3600
    assert v2.extra["population"] == 80 and v2.success == v1.success and v2.cost_rule == v1.cost_rule
    assert dict(v2.env_kwargs) == dict(v1.env_kwargs) and dict(v2.tunable) == dict(v1.tunable)
    # RankGA evaluates its population twice a generation: v1's 3,200 end in its 20th generation
    config = RankGAConfig(pop_size=80, n_generations=40)
    assert config.pop_size * (1 + 2 * config.n_generations) == v2.extra["evaluations"]
    assert (v1.extra["evaluations"] - 80) / (2 * 80) == 19.5


def test_a_rankga_run_of_n_generations_fills_v2s_budget_exactly():
    """The monitor's stop and the GA's own last generation coincide: 2 generations of 4 genomes
    racing 2 at a time are 4 + 2 x 2 x 4 = 20 evaluations, the short task's whole budget."""
    from baselines.evolution.rankga import RankGA, RankGAConfig
    from baselines.harness_methods import NeuroEvolutionMethod, _Setup, race_torcs_actions

    v2 = get_task("race-cars-per-race-v2")
    task = dataclasses.replace(v2, extra=_frozen({**v2.extra, "evaluations": 20, "population": 4}),
                               env_kwargs=_frozen({**v2.env_kwargs, "max_steps": 100}))
    method = NeuroEvolutionMethod(
        "rankga-tiny", _Setup("torcs", "continuous", "manual", (10,), 5, 2),
        lambda n, rng: RankGA(n, rng, RankGAConfig(pop_size=4, n_generations=2)), race_torcs_actions,
        criteria=True, generations=2)
    monitor = LearningCostMonitor(task)
    method.train(task, monitor, seed=0)  # returns after its 2nd generation, before the monitor stops it
    record = monitor.summary()
    assert record["agent_episodes"] == 20 and record["race"]["run"]["cars"] == 20
    assert record["race"]["cars"] == 4  # the final population: the 2nd generation's mutated 4
