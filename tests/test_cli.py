"""The robo-arena command line: every sub-command runs and says what is wrong on bad input."""

import imageio.v2 as imageio
import pytest

from robo_arena.cli import main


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


def test_play_rejects_a_bad_output_name(tmp_path):
    with pytest.raises(SystemExit, match="gif or .mp4"):
        main(["play", "race_v0", "--out", str(tmp_path / "race.png")])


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
    (["bench", "--seeds", "0"], "--seeds 0"),
    (["bench", "--first-seed", "-1"], "--first-seed -1"),
    (["bench", "--workers", "0", "--executor", "process"], "--workers 0"),
    (["bench", "--budget", "-5"], "budget=-5"),
    (["bench", "--target", "0"], "target=0.0 is not allowed for race-clean-laps-v0"),
    (["bench", "--target", "2.5"], "allowed: a whole number >= 1"),
    (["bench", "--methods", "bbr", "nope"], "unknown method 'nope'"),
    (["train", "bbr", "--task", "hunt-v0", "--target", "1.5"], "allowed: a number from 0 to 1"),
    (["train", "bbr", "--seed", "-3"], "seed=-3 is not allowed"),
])
def test_bad_grid_arguments_are_named_before_any_run_starts(argv, named, tmp_path, capsys):
    out = ["--out", str(tmp_path / "results")] if argv[0] == "bench" else []
    assert main(argv + out) == 2
    captured = capsys.readouterr()
    assert named in captured.err
    assert "grid:" not in captured.err  # refused before the grid's progress bar
    assert not (tmp_path / "results").exists()  # and before its results directory
