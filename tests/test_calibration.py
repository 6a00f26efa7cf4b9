"""Calibration records (robo_arena/bench/calibration.py, docs/tasks/calibration.md): the command
writes a record that validates, a bad task id names the tasks, ``robo-arena list`` marks a task
whose references all miss its target "unproven", and each task page's calibration line is the
one its committed record gives."""

from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest

from robo_arena.bench import calibration
from robo_arena.bench.calibration import (
    CALIBRATION_DIR,
    calibrate,
    calibration_status,
    load_record,
    page_line,
    page_line_of,
    play_fixed_policy,
    validate,
)
from robo_arena.bench.tasks import PHOTOTAXIS_V0, RACE_CLEAN_LAPS_V1, TASKS
from robo_arena.cli import main
from robo_arena.errors import UserError

# phototaxis-v0 made small: few evaluation epochs, evaluated often (its id says it is a variant)
SMALL = dataclasses.replace(
    PHOTOTAXIS_V0,
    id="phototaxis-v0[calibration-test]",
    evaluation={**PHOTOTAXIS_V0.evaluation, "every": 3, "epochs": 4, "test_epochs": 4},
)


@pytest.fixture(scope="module")
def small_record(tmp_path_factory):
    out = tmp_path_factory.mktemp("calibration")
    published = tmp_path_factory.mktemp("published")
    grid = published / "grid"
    grid.mkdir()
    rows = [  # a learning method's committed runs of the task: one solved, one not
        {"task": SMALL.id, "method": "ppo", "seed": 0, "budget": 1000, "solved": True, "cost": 12, "env_steps": 400,
         "agent_steps": 400, "wall_time": 1.0, "curve": [], "best_progress": 0.95},
        {"task": SMALL.id, "method": "ppo", "seed": 1, "budget": 1000, "solved": False, "cost": 40, "env_steps": 1000,
         "agent_steps": 1000, "wall_time": 2.0, "curve": [], "best_progress": 0.5},
        {"task": "phototaxis-v0[target=0.5]", "method": "ga", "seed": 0, "budget": 1000, "solved": True, "cost": 1,
         "env_steps": 1, "agent_steps": 1, "wall_time": 1.0, "curve": []},  # another task: not read
    ]
    (grid / "results.jsonl").write_text("".join(json.dumps(row) + "\n" for row in rows))
    path = calibrate(SMALL, out, quick=True, published=published)
    return out, json.loads(path.read_text())


def test_the_record_validates_and_holds_the_references(small_record):
    out, record = small_record
    validate(record)
    assert (out / f"{SMALL.id}.png").stat().st_size > 0
    assert load_record(SMALL.id, out) == record
    refs = record["references"]
    # the BBR reaches the light in every layout; charged the training episodes before the first
    # evaluation, as any method would be
    assert refs["bbr"]["reached"] and refs["bbr"]["score"] >= SMALL.target
    assert refs["bbr"]["cost"] == SMALL.evaluation["every"]
    assert not refs["random"]["reached"] and refs["random"]["cost"] is None
    assert refs["random"]["score"] < refs["bbr"]["score"]
    learning = refs["learning"]
    assert (learning["method"], learning["runs"], learning["solved"], learning["cost"]) == ("ppo", 2, 1, 12)
    assert record["reached_by"] == ["bbr", "learning"] and record["status"] == "proven"
    assert record["provenance"]["packages"]["numpy"] == np.__version__
    noise = [point["noise"] for point in record["difficulty"]["points"]]
    assert noise == list(calibration.QUICK_NOISE_LEVELS)
    # no noise is the BBR itself
    assert record["difficulty"]["points"][0]["scores"] == [refs["bbr"]["score"]]


def test_a_record_whose_status_disagrees_with_its_references_is_refused(small_record):
    _, record = small_record
    wrong = copy.deepcopy(record)
    wrong["references"]["bbr"]["reached"] = False
    with pytest.raises(UserError, match=r"reached by \['bbr', 'learning'\]\) but .* \(reached by \['learning'\]\)"):
        validate(wrong)
    wrong["references"]["learning"]["reached"] = False
    with pytest.raises(UserError, match="disagrees with its 1 solved runs"):
        validate(wrong)
    wrong["references"]["learning"]["solved"] = 0
    with pytest.raises(UserError, match="status 'proven' .* but its references say 'unproven'"):
        validate(wrong)
    del wrong["difficulty"]
    with pytest.raises(UserError, match="difficulty"):
        validate(wrong)


def _missing_everywhere(record: dict) -> dict:
    record = copy.deepcopy(record)
    for ref in record["references"].values():
        ref["reached"] = False
        ref["cost"] = None
    record["references"]["learning"]["solved"] = 0
    record["reached_by"], record["status"] = [], "unproven"
    return record


def test_list_marks_a_task_whose_references_all_miss_as_unproven(small_record, tmp_path, monkeypatch, capsys):
    _, record = small_record
    task = TASKS["phototaxis-v0"]
    as_task = {**record, "task": task.id, "task_config": calibration.task_settings(task)}
    monkeypatch.setattr(calibration, "CALIBRATION_DIR", tmp_path)

    def listed() -> str:
        assert main(["list"]) == 0
        return next(line for line in capsys.readouterr().out.splitlines() if line.startswith(f"  {task.id}"))

    assert listed().startswith(f"  {task.id} [uncalibrated]: ")
    (tmp_path / f"{task.id}.json").write_text(json.dumps(as_task))
    assert calibration_status(task) == "proven"
    assert listed().startswith(f"  {task.id}: ")
    (tmp_path / f"{task.id}.json").write_text(json.dumps(_missing_everywhere(as_task)))
    assert calibration_status(task) == "unproven"
    assert listed().startswith(f"  {task.id} [unproven]: ")
    other_target = {**as_task, "task_config": {**as_task["task_config"], "target": 0.5}}
    (tmp_path / f"{task.id}.json").write_text(json.dumps(other_target))
    assert listed().startswith(f"  {task.id} [stale]: ")


def test_the_unproven_page_line_says_so(small_record):
    _, record = small_record
    assert "**proven**: the target 0.9 is reached by the BBR and ppo (learning)" in page_line(record)
    line = page_line(_missing_everywhere(record))
    assert "**unproven**: no reference reaches the target 0.9" in line


def test_a_task_the_bbr_cannot_drive_records_it_as_not_applicable(tmp_path, monkeypatch):
    from robo_arena.bench import reference_methods
    from robo_arena.bench.method_fit import drives

    # a BBR rule that leaves lasers7_raw out, so that the task is one the BBR cannot drive
    monkeypatch.setattr(reference_methods, "BBR_DRIVES", (drives("robo_arena.race_v0", sensors=("torcs", "lasers7")),))
    task = dataclasses.replace(RACE_CLEAN_LAPS_V1, id="race-clean-laps-v1[calibration-test]")
    published = tmp_path / "published"
    (published / "grid").mkdir(parents=True)
    row = {"task": task.id, "method": "ga-seed003-paper", "budget": 1000, "cost": 30, "env_steps": 1,
           "agent_steps": 1, "wall_time": 1.0, "curve": [], "best_progress": 100}
    (published / "grid" / "results.jsonl").write_text(
        "".join(json.dumps({**row, "seed": seed, "solved": seed == 1}) + "\n" for seed in range(3)))
    record = json.loads(calibrate(task, tmp_path / "out", quick=True, published=published).read_text())
    validate(record)
    bbr = record["references"]["bbr"]
    assert bbr["kind"] == "not_applicable" and "sensors fixed: 'lasers7_raw'" in bbr["reason"]
    assert record["difficulty"]["available"] is False and "sensors fixed" in record["difficulty"]["reason"]
    assert record["references"]["random"]["kind"] == "fixed"
    assert record["references"]["learning"]["solved"] == 1
    assert record["reached_by"] == ["learning"] and record["status"] == "proven"
    assert "BBR not applicable (the BBR cannot drive the task: sensors fixed" in page_line(record)
    assert (tmp_path / "out" / f"{task.id}.png").stat().st_size > 0
    unproven = copy.deepcopy(record)  # without a solved learning run, nothing proves it
    unproven["references"]["learning"] = None
    unproven["reached_by"], unproven["status"] = [], "unproven"
    validate(unproven)
    unproven["reached_by"], unproven["status"] = ["bbr"], "proven"
    with pytest.raises(UserError, match="its references say 'unproven'"):
        validate(unproven)


def test_a_bad_task_id_names_the_tasks(capsys):
    assert main(["calibrate", "no-such-task-v0", "--out", "/tmp/never-written"]) == 2
    error = capsys.readouterr().err
    assert "unknown task 'no-such-task-v0'" in error
    for task_id in TASKS:
        assert task_id in error


def test_a_method_that_does_not_fit_is_refused_before_any_run(capsys, tmp_path):
    assert main(["calibrate", "hunt-v0", "--method", "random", "--out", str(tmp_path)]) == 2
    assert "does not train on task hunt-v0" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_observation_noise_stays_in_the_space_and_is_none_at_zero():
    low, high = np.zeros(5, np.float32), np.ones(5, np.float32)
    obs = np.full(5, 0.5, np.float32)
    rng = np.random.default_rng(0)
    assert calibration._NoisyObservations(0.0, low, high, rng)(obs) is obs
    noisy = calibration._NoisyObservations(0.4, low, high, rng)(np.tile(obs, (200, 1)))
    assert noisy.dtype == np.float32 and noisy.min() >= 0.0 and noisy.max() <= 1.0
    assert 0.3 < noisy.std() < 0.4  # sigma 0.4 of the range, less what the clipping takes off


def test_noise_makes_the_bbr_worse():
    clean = play_fixed_policy(SMALL, "bbr", 0, sigma=0.0)
    noisy = play_fixed_policy(SMALL, "bbr", 0, sigma=0.4)
    assert noisy["score"] < clean["score"]


@pytest.mark.parametrize("task_id", list(TASKS))
def test_each_task_page_shows_its_committed_record(task_id):
    task = TASKS[task_id]
    record = load_record(task_id)
    if record is None:
        assert page_line_of(task) is None, f"{task.doc} has a calibration line but no record in {CALIBRATION_DIR}"
        pytest.skip(f"{task_id} is not calibrated yet: robo-arena calibrate {task_id}")
    assert not record["quick"], "a committed calibration record is a full one (no --quick)"
    assert calibration_status(task) == record["status"], "the record is of another configuration of the task"
    assert page_line_of(task) == page_line(record), f"rebuild it: robo-arena calibrate {task_id}"
