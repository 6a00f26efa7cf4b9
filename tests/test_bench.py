"""The harness: the monitor charges what happened, grids resume, executors agree, reports."""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from robo_arena.bench.grid import RunSpec, load_results, run_grid
from robo_arena.bench.methods import METHODS
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.report import COLUMNS, write_report
from robo_arena.bench.tasks import get_task

ROOT = Path(__file__).resolve().parent.parent
QUICK = dict(budget=6000, target=1)


class UnderReportingMethod:
    """Drives random cars into the walls and claims it crashed none."""

    name = "liar"

    def __init__(self):
        self.claimed_cost = 0
        self.seen_crashes = 0

    def train(self, task, monitor, seed):
        env = monitor.make_env(n_cars=4)
        rng = np.random.default_rng(seed)
        while True:
            env.reset(seed=int(rng.integers(1000)))
            while env.agents:
                actions = {agent: np.array([rng.uniform(-1, 1), 1.0, 0.0]) for agent in env.agents}
                _, _, terminations, _, infos = env.step(actions)
                self.seen_crashes += sum(1 for a in terminations if terminations[a] and infos[a]["crashed"])


def test_a_method_that_under_reports_is_still_charged():
    task = get_task("race-clean-laps-v0", target=5)
    monitor = LearningCostMonitor(task, budget=3000)
    method = UnderReportingMethod()
    with pytest.raises(TrainingStopped, match="budget"):
        method.train(task, monitor, seed=0)
    assert method.claimed_cost == 0
    assert monitor.record.cost == method.seen_crashes > 0
    assert monitor.record.agent_steps >= 3000 and monitor.record.stop_reason == "budget"
    with pytest.raises(TrainingStopped):  # every later call is refused
        monitor.make_env(n_cars=1)


def test_success_ends_training_and_freezes_the_figures():
    task = get_task("race-clean-laps-v0", target=1)
    monitor = LearningCostMonitor(task, budget=100_000)
    with pytest.raises(TrainingStopped, match="solved"):
        METHODS["bbr"]().train(task, monitor, seed=0)
    record = monitor.record
    assert record.solved and record.cost_at_success == 0 and record.best_progress >= 1
    assert record.agent_steps_at_success == record.agent_steps < 2000  # one lap of circuit


def test_tasks_fix_their_configuration():
    task = get_task("race-clean-laps-v0")
    with pytest.raises(ValueError, match="crash"):
        task.make_env(crash="damage")
    with pytest.raises(ValueError, match="n_cars"):
        task.make_env(n_cars=17)
    with pytest.raises(ValueError, match="unknown task"):
        get_task("race-nope-v0")
    assert get_task("race-clean-laps-v0", target=3).id == "race-clean-laps-v0[target=3]"


@pytest.mark.parametrize("task, overrides, named", [
    ("race-clean-laps-v0", dict(target=0), "allowed: a whole number >= 1"),
    ("race-clean-laps-v0", dict(target=1.5), "target=1.5"),
    ("race-clean-laps-v0", dict(target=True), "target=True"),
    ("race-cars-per-race-v0", dict(target=-2), "cars that finish"),
    ("hunt-v0", dict(target=1.2), "allowed: a number from 0 to 1"),
    ("hunt-v0", dict(target=float("nan")), "target=nan"),
    ("phototaxis-v0", dict(budget=0), "budget=0"),
    ("phototaxis-v0", dict(budget=2.5), "budget=2.5"),
])
def test_task_variants_refuse_targets_and_budgets_they_cannot_use(task, overrides, named):
    with pytest.raises(ValueError, match=re.escape(named)):
        get_task(task, **overrides)


def test_a_grid_refuses_a_bad_cell_before_running_any(tmp_path):
    specs = [RunSpec("race-clean-laps-v0", "bbr", 0, **QUICK), RunSpec("race-clean-laps-v0", "bbr", -1, **QUICK)]
    with pytest.raises(ValueError, match="seed=-1"):
        run_grid(specs, tmp_path / "grid")
    assert not (tmp_path / "grid").exists()  # the good cell did not run either
    assert get_task("hunt-v0", target=0.0).target == 0.0 and get_task("hunt-v0", target=1).target == 1
    assert get_task("race-clean-laps-v0", target=2.0).id == "race-clean-laps-v0[target=2]"


def _specs():
    return [RunSpec("race-clean-laps-v0", method, seed, **QUICK) for method in ("bbr", "random") for seed in (0, 1)]


def _comparable(results):
    return sorted(
        (r["task"], r["method"], r["seed"], r["cost"], r["solved"], r["env_steps"], r["agent_steps"],
         json.dumps(r["curve"]))
        for r in results
    )


def test_tiny_grid_writes_the_report(tmp_path):
    results = run_grid(_specs(), tmp_path, progress=False)
    assert len(results) == 4
    report = write_report(tmp_path).read_text()
    header = next(line for line in report.splitlines() if line.startswith("| method"))
    assert header == "| " + " | ".join(COLUMNS) + " |"
    for name in ("cost_boxplot_race-clean-laps-v0_target_1_.png", "curves_race-clean-laps-v0_target_1_.png",
                 "survival_race-clean-laps-v0_target_1_.png"):
        image = tmp_path / name
        assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and image.stat().st_size > 5000
        assert f"({name})" in report
    bbr_row = next(line for line in report.splitlines() if line.startswith("| bbr"))
    assert "| 2/2 [0.34, 1.00] | 0 |" in bbr_row  # solved runs, Wilson interval, none censored
    export = json.loads((tmp_path / "marl_eval.json").read_text())
    assert set(export["race"]["race-clean-laps-v0[target=1]"]) == {"bbr", "random"}
    with open(tmp_path / "runs.csv", newline="") as handle:  # the tidy CSV beside the report
        rows = list(csv.DictReader(handle))
    assert sorted((row["method"], int(row["seed"]), row["solved"]) for row in rows) == sorted(
        (r["method"], r["seed"], str(r["solved"])) for r in results)


def test_serial_and_dask_grids_agree(tmp_path):
    pytest.importorskip("distributed")
    serial = run_grid(_specs(), tmp_path / "serial", progress=False)
    dask = run_grid(_specs(), tmp_path / "dask", executor="dask", n_workers=2, progress=False)
    assert _comparable(serial) == _comparable(dask)


def test_a_killed_grid_resumes_without_redoing_finished_runs(tmp_path):
    script = (
        "import sys; from robo_arena.bench.grid import RunSpec, run_grid; "
        f"specs = [RunSpec('race-clean-laps-v0', m, s, budget={QUICK['budget']}, target={QUICK['target']}) "
        "for m in ('bbr', 'random') for s in (0, 1)]; "
        "run_grid(specs, sys.argv[1], progress=False)"
    )
    killed = tmp_path / "killed"
    process = subprocess.Popen([sys.executable, "-c", script, str(killed)], cwd=ROOT)
    results_file = killed / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (results_file.exists() and results_file.read_text().count("\n") >= 2):
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    finished_before = load_results(killed)
    assert 2 <= len(finished_before) < 4, "the kill should land in the middle of the grid"
    resumed = run_grid(_specs(), killed, progress=False)
    lines = results_file.read_text().splitlines()
    assert len(lines) == 4  # nothing was redone
    uninterrupted = run_grid(_specs(), tmp_path / "whole", progress=False)
    assert _comparable(resumed) == _comparable(uninterrupted)
    table = [line for line in write_report(killed).read_text().splitlines() if line.startswith("| ")]
    whole = [line for line in write_report(tmp_path / "whole").read_text().splitlines() if line.startswith("| ")]
    strip_time = lambda rows: [row.rsplit("|", 2)[0] for row in rows]  # noqa: E731  (wall time differs)
    assert strip_time(table) == strip_time(whole)


def test_a_line_torn_by_a_kill_costs_only_its_own_run(tmp_path):
    """A record cut short mid-write is skipped and redone; the next record is not glued onto it."""
    specs = [RunSpec("race-clean-laps-v0", "bbr", seed, **QUICK) for seed in (0, 1)]
    run_grid(specs[:1], tmp_path, progress=False)
    path = tmp_path / "results.jsonl"
    path.write_text(path.read_text() + '{"task": "race-clean-laps-v0[target=1]", "method": "bbr", "se')
    results = run_grid(specs, tmp_path, progress=False)
    assert sorted(r["seed"] for r in results) == [0, 1]
    assert len(path.read_text().splitlines()) == 3  # seed 0, the torn line, seed 1 on its own line


def test_a_tunable_argument_overrides_the_task_default():
    env = get_task("race-clean-laps-v0").make_env(sensors="torcs", n_cars=2)
    assert env.observation_space("car_0").shape == (60,) and env.config.crash == "destroy"


def test_the_documented_outside_algorithm_example_runs(tmp_path, monkeypatch):
    import re

    text = (ROOT / "docs" / "benchmarking-your-algorithm.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    namespace = {}
    try:
        exec(compile(code, "benchmarking-your-algorithm.md", "exec"), namespace)
    finally:
        METHODS.pop("hill-climber", None)
    assert "| hill-climber |" in (tmp_path / "results" / "mine" / "report.md").read_text()


@pytest.mark.parametrize("name", ["ga-seed003", "rankga-seed000", "ppo"])
def test_learning_methods_train_through_the_monitor(name):
    from robo_arena.bench.grid import run_one

    result = run_one(RunSpec("race-clean-laps-v0", name, 0, budget=4000, target=1))
    assert result["stop_reason"] == "budget" and result["agent_steps"] >= 4000
    assert result["cost"] > 0  # random networks crash, and every crash is charged
    again = run_one(RunSpec("race-clean-laps-v0", name, 0, budget=4000, target=1))
    assert (again["cost"], again["env_steps"], again["curve"]) == (result["cost"], result["env_steps"], result["curve"])


def test_hunt_is_judged_on_uncharged_evaluation_epochs():
    from robo_arena.bench.grid import run_one

    # BBR catches the BBR prey in 75 % of the 40 evaluation epochs: a 0.5 target is met at the
    # first evaluation, after 20 charged training epochs; the 40 evaluation epochs are free.
    solved = run_one(RunSpec("hunt-v0", "bbr", 0, target=0.5))
    assert solved["solved"] and solved["stop_reason"] == "solved"
    assert solved["cost"] == 20 and solved["episodes"] == 20
    (episodes, agent_steps, cost, score), = solved["evaluations"]  # exactly one evaluation
    assert (episodes, agent_steps, cost) == (20, solved["agent_steps"], 20) and score == pytest.approx(0.75)


def test_a_method_that_offers_no_controller_is_never_judged_successful():
    task = get_task("hunt-v0", target=0.0)
    monitor = LearningCostMonitor(task, budget=25 * 400)
    env = monitor.make_env()
    with pytest.raises(TrainingStopped, match="budget"):
        while True:
            env.reset(seed=0)
            while env.agents:
                env.step({agent: np.zeros(2) for agent in env.agents})
    assert not monitor.record.solved and monitor.record.evaluations == []
    assert monitor.record.cost == monitor.record.episodes >= 25


@pytest.mark.parametrize("task, name", [("hunt-v0", "ga-seed004"), ("hunt-v0", "ppo"), ("hunt-v0", "coevolution-seed004"),
                                        ("evade-v0", "ga-seed004")])
def test_hunt_methods_train_and_are_evaluated(task, name):
    from robo_arena.bench.grid import run_one

    result = run_one(RunSpec(task, name, 0, budget=22 * 400))
    assert result["stop_reason"] == "budget" and not result["solved"]
    assert result["cost"] == result["episodes"] >= 22  # every training epoch is charged
    evaluations = result["evaluations"]  # after every 20 charged epochs (evade's epochs end early)
    assert len(evaluations) == (result["episodes"] - 1) // 20 >= 1
    for k, (episodes, _, cost, score) in enumerate(evaluations, start=1):
        assert episodes == cost == 20 * k and 0.0 <= score <= 1.0


def test_evade_is_hunt_seen_from_the_prey():
    """The BBR pair on the same 40 evaluation epochs: the prey escapes exactly where the
    predator fails (hunt-v0 capture 0.75, evade-v0 escape 0.25)."""
    from robo_arena.bench.grid import run_one

    hunt = run_one(RunSpec("hunt-v0", "bbr", 0, target=0.5))
    evade = run_one(RunSpec("evade-v0", "bbr", 0, target=0.2))
    assert evade["solved"] and evade["cost"] == 20
    assert evade["evaluations"][0][3] == pytest.approx(1.0 - hunt["evaluations"][0][3]) == pytest.approx(0.25)


def test_cars_per_race_records_table_4(tmp_path):
    """race-cars-per-race-v0 charges races, and records finishers and the best car of the run."""
    from robo_arena.bench.grid import run_one

    bbr = run_one(RunSpec("race-cars-per-race-v0", "bbr", 0))
    assert bbr["solved"] and bbr["cost"] == 1  # the BBR finishes its first race
    assert bbr["race"]["finishers"] == 1 and bbr["race"]["best_distance_left_m"] == 0.0
    assert 50 < bbr["race"]["best_time_s"] < 90
    rankga = run_one(RunSpec("race-cars-per-race-v0", "rankga-seed000-k4", 0, budget=8000))
    assert not rankga["solved"] and rankga["cost"] == rankga["episodes"] > 1
    race = rankga["race"]
    assert race["finishers"] == 0 and race["best_time_s"] is None and race["cars"] >= 4 * (rankga["cost"] - 1)
    # measured from the start line: a car still on the grid has a lap and its grid gap to go
    assert 0 < race["best_distance_left_m"] < 1900 + 30
    for result in (bbr, rankga):
        (tmp_path / "results.jsonl").open("a").write(json.dumps(result) + "\n")
    report = write_report(tmp_path).read_text()
    assert "| rankga-seed000-k4 | 1 | 0.0 | NA |" in report and "| bbr | 1 | 1.0 | 65." in report


def test_harness_race_scores_race_distance_not_grid_slot():
    """ga-seed003's races: copies of one straight-ahead, always-accelerating genome in grid rows
    0-2 of the left column stop at one spot of the hairpin and get the same distance, not the
    8 m per row more that the distance each car covered would give them."""
    from baselines.controllers import FeedForward
    from baselines.harness_methods import ga_seed003
    from robo_arena import race_v0

    method = ga_seed003()
    network = FeedForward(8, (64, 64), 2)
    genome = np.zeros(network.n_params)
    genome[-2:] = [-5.0, 0.0]  # output biases: steer sigmoid(-5) <= 0.2 none, throttle 0.5 accelerate
    env = race_v0.parallel_env(n_cars=6, sensors="lasers7", action_type="discrete", car_collisions=False)
    distance, _ = method.race(env, network, np.tile(genome, (6, 1)), seed=0)
    left_column = distance[[0, 2, 4]]
    assert left_column.min() > 80.0 and np.ptp(left_column) < 2.0, distance
