"""The robo-arena command line: every sub-command runs and says what is wrong on bad input."""

import importlib.util
import os
from pathlib import Path

import imageio.v2 as imageio
import pytest

from robo_arena import cli
from robo_arena.cli import main
from robo_arena.errors import UserError


def test_help_everywhere(capsys):
    for argv in ([], ["list"], ["play"], ["train"], ["bench"], ["report"]):
        with pytest.raises(SystemExit) as exit_info:
            main(argv + ["--help"])
        assert exit_info.value.code == 0
    assert "usage: robo-arena" in capsys.readouterr().out


def test_list_names_environments_tasks_and_methods(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("robo_arena/Race-v0", "robo_arena/Rover-v0", "robo_arena/Phototaxis-v0", "race-clean-laps-v0",
                 "race-cars-per-race-v0", "evade-v0", "rover-route-v0", "phototaxis-v0", "bbr", "ppo", "ga-seed003",
                 "rankga-seed000", "rankga-seed000-k16", "ga-seed002", "ga-seed001-trnn", "coevolution-seed004"):
        assert name in out


def test_play_writes_a_gif(tmp_path, capsys):
    out = tmp_path / "race.gif"
    assert main(["play", "race_v0", "--set", "n_cars=2", "--set", "track=oval", "--steps", "60", "--out", str(out)]) == 0
    frames = imageio.mimread(out)
    assert len(frames) > 10 and frames[0].ndim == 3
    printed = capsys.readouterr().out
    assert "car_1: lap=0" in printed and "car_2" not in printed


@pytest.mark.parametrize("env", ["predator_prey_v0", "rover_v0", "phototaxis_v0"])
def test_play_any_environment_with_its_bbr(env, tmp_path, capsys):
    out = tmp_path / f"{env}.gif"
    assert main(["play", env, "--steps", "40", "--frame-every", "8", "--out", str(out)]) == 0
    assert len(imageio.mimread(out)) >= 5
    assert "40 steps" in capsys.readouterr().out


def test_play_names_a_bad_environment_argument(tmp_path, capsys):
    assert main(["play", "race_v0", "--set", "n_cars=99", "--out", str(tmp_path / "x.gif")]) == 2
    assert "n_cars" in capsys.readouterr().err


def test_play_rejects_a_bad_output_name_before_the_episode(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "_make_env", lambda args: pytest.fail("the env was built before --out was checked"))
    assert main(["play", "race_v0", "--out", str(tmp_path / "race.png")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "race.png" in err and "allowed: .gif, .mp4" in err
    (tmp_path / "file").write_text("")
    assert main(["play", "race_v0", "--out", str(tmp_path / "file" / "race.gif")]) == 2
    assert "is a file, not a directory" in capsys.readouterr().err


def test_play_mp4_needs_the_ffmpeg_plugin_before_the_episode(tmp_path, capsys, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "imageio_ffmpeg" else real(name, *a))
    monkeypatch.setattr(cli, "_make_env", lambda args: pytest.fail("the env was built before --out was checked"))
    assert main(["play", "race_v0", "--out", str(tmp_path / "race.mp4")]) == 2
    err = capsys.readouterr().err
    assert "imageio-ffmpeg" in err and "robo-arena[video]" in err and "race.mp4" in err


def test_play_writes_an_mp4_with_the_video_extra(tmp_path, capsys):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="the video extra is not installed")
    out = tmp_path / "race.mp4"
    assert main(["play", "race_v0", "--set", "n_cars=2", "--steps", "40", "--out", str(out)]) == 0
    assert out.read_bytes()[4:8] == b"ftyp"  # an MP4 (ISO base media) file
    frames = list(imageio_ffmpeg.read_frames(str(out)))
    assert len(frames) - 1 == 12  # the metadata, then every 4th of 40 steps and the first and last


@pytest.mark.parametrize("argv, named", [
    (["play", "race_v0", "--seed", "-1"], "argument --seed: -1 is not allowed; allowed: a whole number >= 0"),
    (["play", "race_v0", "--frame-every", "0"], "argument --frame-every: 0 is not allowed; allowed: a whole number >= 1"),
    (["play", "race_v0", "--steps", "-5"], "argument --steps: -5 is not allowed"),
    (["play", "race_v0", "--steps", "many"], "argument --steps: 'many' is not allowed"),
    (["bench", "--seeds", "0"], "argument --seeds: 0 is not allowed"),
    (["bench", "--first-seed", "-1"], "argument --first-seed: -1 is not allowed"),
    (["bench", "--workers", "0", "--executor", "process"], "argument --workers: 0 is not allowed"),
    (["bench", "--budget", "-5"], "argument --budget: -5 is not allowed"),
    (["bench", "--target", "nan"], "argument --target: nan is not allowed; allowed: a finite number"),
    (["bench", "--cost-budget", "0"], "argument --cost-budget: 0 is not allowed; allowed: a whole number >= 1"),
    (["train", "bbr", "--seed", "-3"], "argument --seed: -3 is not allowed"),
])
def test_bad_numbers_are_refused_by_the_parser(argv, named, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert named in capsys.readouterr().err


def test_bench_out_that_is_a_file_or_cannot_be_written_is_refused_before_any_run(tmp_path, capsys):
    (tmp_path / "results").write_text("")
    assert main(["bench", "--methods", "bbr", "--seeds", "1", "--out", str(tmp_path / "results")]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["bench", "--methods", "bbr", "--seeds", "1", "--out", "/proc/robo-arena-results"]) == 2
    assert "cannot write in /proc" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in a read-only directory")
def test_bench_out_in_a_read_only_directory_is_refused(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        assert main(["bench", "--methods", "bbr", "--seeds", "1", "--out", str(folder / "results")]) == 2
    finally:
        folder.chmod(0o755)
    assert "cannot write in" in capsys.readouterr().err


def test_only_user_errors_are_one_line_and_debug_shows_the_chain(tmp_path, capsys, monkeypatch):
    argv = ["play", "race_v0", "--set", "n_cars=99", "--out", str(tmp_path / "x.gif")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("robo-arena: error: race_v0 with --set") and err.count("\n") == 1
    with pytest.raises(UserError) as excinfo:
        main(["--debug", *argv])
    assert isinstance(excinfo.value.__cause__, ValueError)  # the env's own error, chained

    def broken(args):
        raise ValueError("a bug, not a user error")

    monkeypatch.setattr(cli, "list_environments", broken)
    with pytest.raises(ValueError, match="a bug"):
        main(["list"])


def test_train_and_bench_and_report(tmp_path, capsys):
    assert main(["train", "bbr", "--target", "1"]) == 0
    assert "solved: True" in capsys.readouterr().out
    results = tmp_path / "results"
    argv = ["bench", "--methods", "bbr", "random", "--seeds", "1", "--target", "1", "--budget", "3000",
            "--out", str(results)]
    assert main(argv) == 0
    assert "| random |" in capsys.readouterr().out
    assert main(["report", str(results)]) == 0
    assert "| bbr |" in capsys.readouterr().out


def test_unknown_method_is_a_clear_error(capsys):
    assert main(["train", "nope"]) == 2
    assert "unknown method 'nope'" in capsys.readouterr().err


@pytest.mark.parametrize("argv, named", [
    (["bench", "--target", "0"], "target=0.0 is not allowed for race-clean-laps-v0"),
    (["bench", "--target", "2.5"], "allowed: a whole number >= 1"),
    (["bench", "--methods", "bbr", "nope"], "unknown method 'nope'"),
    (["bench", "--tasks", "nope-v0"], "unknown task 'nope-v0'"),
    (["train", "bbr", "--task", "hunt-v0", "--target", "1.5"], "allowed: a number from 0 to 1"),
    (["bench", "--tasks", "race-cars-per-race-v1", "--methods", "random", "--cost-budget", "100"],
     "cost_budget is not allowed on task race-cars-per-race-v1: it judges its final population"),
])
def test_bad_grid_arguments_are_named_before_any_run_starts(argv, named, tmp_path, capsys):
    out = ["--out", str(tmp_path / "results")] if argv[0] == "bench" else []
    assert main(argv + out) == 2
    captured = capsys.readouterr()
    assert named in captured.err
    assert "grid:" not in captured.err  # refused before the grid's progress bar
    assert not (tmp_path / "results").exists()  # and before its results directory


def test_report_page_that_cannot_be_written_is_refused_before_any_report(tmp_path, capsys):
    grid = tmp_path / "grids" / "a"
    grid.mkdir(parents=True)
    published = Path(__file__).resolve().parent.parent / "results" / "published" / "rover-route-v0"
    (grid / "results.jsonl").write_text((published / "results.jsonl").read_text())
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["report", str(tmp_path / "grids"), "--page", str(blocker / "results.md")]) == 2
    assert "--page" in capsys.readouterr().err
    assert not (grid / "report.md").exists()
    assert main(["report", str(tmp_path / "grids"), "--page", str(tmp_path / "results.txt")]) == 2
    assert "allowed: .md" in capsys.readouterr().err
