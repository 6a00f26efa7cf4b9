"""The results exports load in the tools they are for: marl-eval's pipeline and rliable matrices
run on our marl-eval JSON (real published records, whose grids are not complete), rliable takes
the score matrices, and the CSV has one row per run."""

import copy
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from robo_arena.bench.exports import (
    MARL_EVAL_STEPS, complete_grid, marl_eval_export, rliable_score_matrices, runs_table, write_runs_csv,
)
from robo_arena.bench.grid import load_results

PUBLISHED = Path(__file__).resolve().parent.parent / "results" / "published"


def published(*names: str) -> list[dict]:
    return [r for name in names for r in load_results(PUBLISHED / name)]


def record(task, method, seed, cost=3, solved=True, agent_steps=1000, curve=None, **extra):
    return dict(task=task, method=method, seed=seed, cost=cost, solved=solved, agent_steps=agent_steps,
                env_steps=agent_steps // 2, best_progress=1.0 if solved else 0.5, wall_time=1.5,
                curve=curve if curve is not None else [[100, 0, 0.0], [agent_steps, cost, 1.0]], **extra)


def test_complete_grid_keeps_the_methods_on_every_task_and_their_common_seeds():
    results = [record("race-a-v0", "m1", s) for s in (0, 1, 2)] + [record("race-a-v0", "m2", s) for s in (0, 1)]
    results += [record("race-b-v0", "m1", s) for s in (0, 1, 2)] + [record("race-b-v0", "m2", s) for s in (1, 2)]
    results += [record("race-b-v0", "m3", 0), record("rover-c-v0", "m3", 5)]
    kept, dropped = complete_grid(results)
    assert sorted((r["task"], r["method"], r["seed"]) for r in kept) == [
        ("race-a-v0", "m1", 1), ("race-a-v0", "m2", 1), ("race-b-v0", "m1", 1), ("race-b-v0", "m2", 1),
        ("rover-c-v0", "m3", 5)]
    assert len(kept) + len(dropped) == len(results)


def test_marl_eval_steps_follow_the_curve_and_hold_the_end():
    run = record("race-a-v0", "m1", 0, cost=7, agent_steps=500, curve=[[100, 1, 0.2], [300, 4, 0.6], [500, 7, 1.0]])
    longer = record("race-a-v0", "m2", 0, cost=9, solved=False, agent_steps=1000,
                    curve=[[100, 2, 0.1], [1000, 9, 0.5]])
    steps = marl_eval_export([run, longer], n_steps=4)["race"]["race-a-v0"]["m1"]["seed_0"]
    assert [steps[f"step_{k}"]["step_count"] for k in range(4)] == [250, 500, 750, 1000]
    assert steps["step_0"]["learning_cost"] == [1.0] and steps["step_0"]["progress"] == [0.2]
    assert steps["step_0"]["solved"] == [0.0]
    for k in (1, 2, 3):  # at and after the run's end: its final figures
        assert steps[f"step_{k}"] == {"step_count": steps[f"step_{k}"]["step_count"], "learning_cost": [7.0],
                                      "progress": [1.0], "solved": [1.0]}
    assert steps["absolute_metrics"]["learning_cost"] == [7.0] and steps["absolute_metrics"]["solved"] == [1.0]


def test_marl_eval_pipeline_and_rliable_matrices_run_on_the_export(tmp_path):
    data_processing = pytest.importorskip("marl_eval.utils.data_processing_utils")
    results = published("phototaxis-v0", "race-clean-laps-v0", "race-clean-laps-v0-target10")
    path = tmp_path / "marl_eval.json"
    path.write_text(json.dumps(marl_eval_export(results)))
    raw = json.loads(path.read_text())
    processed = data_processing.data_process_pipeline(raw, metrics_to_normalize=["learning_cost"])
    assert "extra" in processed, "data_process_pipeline refused the export (it returns the raw data then)"
    assert processed["extra"]["number_of_steps"] == MARL_EVAL_STEPS
    kept, _ = complete_grid(results)
    for env, n_tasks in (("phototaxis", 1), ("race", 2)):
        env_runs = [r for r in kept if r["task"].startswith(env)]
        methods = sorted({r["method"] for r in env_runs})
        n_runs = len(env_runs) // (len(methods) * n_tasks)
        matrices, curves = data_processing.create_matrices_for_rliable(
            copy.deepcopy(processed), env, ["learning_cost"])  # it pops processed["extra"]
        assert sorted(matrices["mean_norm_learning_cost"]) == methods
        for method in methods:
            solved = np.array([[float(r["solved"]) for r in env_runs if r["method"] == method and r["task"] == task]
                               for task in dict.fromkeys(r["task"] for r in env_runs)]).T
            np.testing.assert_array_equal(np.sort(matrices["mean_solved"][method], axis=0), np.sort(solved, axis=0))
            assert matrices["mean_norm_learning_cost"][method].shape == (n_runs, n_tasks)
            assert curves["mean_norm_learning_cost"][method].shape == (n_runs, n_tasks, MARL_EVAL_STEPS)
    assert {r["method"] for r in kept if r["task"].startswith("race")} == {"ppo"}  # the one method on both race tasks


def test_rliable_takes_the_score_matrices():
    results = [r for r in published("phototaxis-v0") if r["method"] in ("bbr", "ppo", "ga-seed001-trnn")]
    matrices = rliable_score_matrices(results, "cost")
    assert {m: a.shape for m, a in matrices.items()} == {m: (10, 1) for m in ("bbr", "ppo", "ga-seed001-trnn")}
    bbr_costs = sorted(float(r["cost"]) for r in results if r["method"] == "bbr")
    assert list(matrices["bbr"][:, 0]) == [c for _, c in sorted((r["seed"], float(r["cost"]))
                                                                for r in results if r["method"] == "bbr")]
    assert sorted(matrices["bbr"][:, 0]) == bbr_costs
    with pytest.raises(ValueError, match="has no runs on task"):
        rliable_score_matrices(published("phototaxis-v0") + published("rover-route-v0"), "cost",
                               tasks=["phototaxis-v0", "rover-route-v0"])
    rly = pytest.importorskip("rliable.library")
    metrics = pytest.importorskip("rliable.metrics")
    estimates, intervals = rly.get_interval_estimates(matrices, lambda x: np.array([metrics.aggregate_iqm(x)]),
                                                      reps=50)
    assert set(estimates) == set(matrices) and all(intervals[m].shape == (2, 1) for m in matrices)


def test_runs_csv_has_one_row_per_run_and_every_scalar_field(tmp_path):
    results = published("rover-route-v0")
    results[0] = dict(results[0], versions={"numpy": "2.4.6", "pymunk": "7.4.0"})
    path = write_runs_csv(results, tmp_path / "runs.csv")
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(results)
    columns, _ = runs_table(results)
    assert list(rows[0]) == columns and columns[:3] == ["task", "method", "seed"]
    assert "curve" not in columns and "evaluations" not in columns
    assert rows[0]["versions.numpy"] == "2.4.6" and rows[1]["versions.numpy"] == ""
    for row, result in zip(rows, results):
        assert (row["task"], row["method"], int(row["seed"])) == (result["task"], result["method"], result["seed"])
        assert float(row["cost"]) == result["cost"] and row["solved"] == str(result["solved"])
