"""Watchers of a run (robo_arena.bench.watchers): the monitor shows them the record as training
goes, they never change the result; the CLI's -v/-q, progress bars and --tensorboard."""

import importlib.util
import io
import logging

import pytest

from robo_arena import cli
from robo_arena.bench import grid
from robo_arena.bench.grid import RunSpec, run_one
from robo_arena.bench.monitor import LearningCostMonitor, TrainingStopped
from robo_arena.bench.tasks import get_task
from robo_arena.bench.watchers import ProgressBar
from robo_arena.cli import main

QUICK = dict(budget=3000, target=1)
VARYING = ("wall_time", "cpu_time", "provenance")  # the only fields that differ between two runs


def _same(a: dict, b: dict) -> bool:
    return {k: v for k, v in a.items() if k not in VARYING} == {k: v for k, v in b.items() if k not in VARYING}


def test_watchers_see_every_curve_sample_and_the_stop():
    monitor = LearningCostMonitor(get_task("race-clean-laps-v0", target=1), budget=5000, curve_every=1000)
    seen = []
    monitor.watch(lambda record: seen.append((record.agent_steps, record.cost, record.stop_reason)))
    env = monitor.make_env(n_cars=2)
    env.reset(seed=0)
    with pytest.raises(TrainingStopped):
        while True:
            env.step({agent: env.action_space(agent).sample() for agent in env.agents})
            if not env.agents:
                env.reset()
    assert [s[:2] for s in seen[:-1]] == [tuple(sample[:2]) for sample in monitor.record.curve[:-1]]
    assert seen[-1] == (monitor.record.agent_steps, monitor.record.cost, "budget")
    assert len(seen) >= 5  # every 1000 of 5000 agent-steps, then the stop
    with pytest.raises(TypeError, match="callable"):
        monitor.watch("not a function")


def test_evaluations_are_shown_to_watchers():
    seen = []
    monitor = LearningCostMonitor(get_task("phototaxis-v0"), budget=50_000)
    monitor.watch(lambda record: seen.append(len(record.evaluations)))
    from robo_arena.bench.methods import make_method

    with pytest.raises(TrainingStopped):
        make_method("bbr").train(monitor.task, monitor, 0)
    assert monitor.record.stop_reason == "solved" and monitor.record.evaluations
    assert len(monitor.record.evaluations) in seen  # a call after the evaluation that solved it


def test_progress_bar_shows_agent_steps_against_the_budget_and_the_cost():
    stream = io.StringIO()
    bar = ProgressBar(3000, "bbr seed 0", enabled=True, file=stream)
    assert not bar.bar.disable
    monitor = LearningCostMonitor(get_task("race-clean-laps-v0", target=1), budget=3000)
    monitor.watch(bar)
    env = monitor.make_env(n_cars=2)
    env.reset(seed=0)
    with pytest.raises(TrainingStopped):
        while True:
            env.step({agent: env.action_space(agent).sample() for agent in env.agents})
            if not env.agents:
                env.reset()
    text = stream.getvalue()
    assert "bbr seed 0" in text and "agent-step" in text and "3.00k" in text
    assert f"cost {monitor.record.cost}" in text
    assert bar.bar.n == 3000
    assert ProgressBar(10, "x", file=io.StringIO()).bar.disable  # auto: off when not a terminal


def test_a_run_with_its_watchers_gives_the_same_record(tmp_path):
    spec = RunSpec("race-clean-laps-v0", "random", 0, **QUICK)
    plain = run_one(spec)
    watched = run_one(spec, progress=True, tensorboard=tmp_path / "tb" if importlib.util.find_spec("tensorboard") else None)
    assert _same(plain, watched)


def test_cli_logs_status_to_stderr_and_quiet_keeps_warnings_only(tmp_path, capsys):
    out = tmp_path / "race.gif"
    assert main(["play", "race_v0", "--set", "n_cars=2", "--steps", "200", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert f"wrote {out}" in captured.err and "step   200: 2 agents active" in captured.err
    assert "car_1" in captured.out and "wrote" not in captured.out  # the outcome is the output
    assert main(["-q", "play", "race_v0", "--set", "n_cars=2", "--steps", "200", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "car_1" in captured.out
    assert main(["-v", "play", "race_v0", "--set", "n_cars=2", "--steps", "20", "--out", str(out)]) == 0
    assert "INFO robo_arena.cli: wrote" in capsys.readouterr().err
    project = logging.getLogger("robo_arena")
    assert project.level == logging.NOTSET and project.handlers == []  # main() leaves logging as it was
    with pytest.raises(SystemExit):
        main(["-v", "-q", "list"])
    assert "not allowed with argument" in capsys.readouterr().err


def test_quiet_turns_the_run_bars_off(tmp_path, monkeypatch):
    asked = []
    real = grid.run_one

    def spy(spec, progress=False, tensorboard=None):
        asked.append(progress)
        return real(spec, progress=progress, tensorboard=tensorboard)

    monkeypatch.setattr(cli, "run_one", spy, raising=False)
    monkeypatch.setattr(grid, "run_one", spy)
    assert main(["train", "random", "--budget", "2000", "--target", "1"]) == 0
    assert main(["-q", "train", "random", "--budget", "2000", "--target", "1"]) == 0
    assert asked == [True, False]


def test_tensorboard_without_its_package_is_refused_before_any_run(tmp_path, monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "tensorboard" else real(name, *a))
    monkeypatch.setattr(grid, "run_one", lambda *a, **k: pytest.fail("a run started before --tensorboard was checked"))
    monkeypatch.setattr(grid, "run_grid", lambda *a, **k: pytest.fail("a grid started before --tensorboard was checked"))
    for argv in (["train", "bbr", "--tensorboard", str(tmp_path / "tb")],
                 ["bench", "--methods", "bbr", "--out", str(tmp_path / "r"), "--tensorboard", str(tmp_path / "tb")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "--tensorboard" in err and "robo-arena[tensorboard]" in err


def test_tensorboard_logs_the_runs_scalars(tmp_path, capsys):
    pytest.importorskip("tensorboard", reason="the tensorboard extra is not installed")
    pytest.importorskip("torch")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    results, logs = tmp_path / "results", tmp_path / "tb"
    assert main(["bench", "--methods", "bbr", "random", "--seeds", "1", "--target", "1", "--budget", "3000",
                 "--out", str(results), "--tensorboard", str(logs)]) == 0
    for method in ("bbr", "random"):
        run = logs / "race-clean-laps-v0[target=1]" / method / "seed0"
        events = EventAccumulator(str(run))
        events.Reload()
        assert {"cost", "best_progress", "episodes", "env_steps"} <= set(events.Tags()["scalars"])
        last = events.Scalars("cost")[-1]
        record = next(r for r in grid.load_results(results) if r["method"] == method)
        assert last.step == record["agent_steps"] and last.value == record["cost"]
