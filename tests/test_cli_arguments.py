"""The evolution and PPO command lines refuse bad input before any compute: one line, exit 2, the
option named (issue 27); robo-arena's own cases are in test_cli.py."""

import pytest

from baselines.evaluation import evolve
from baselines.evaluation.runner import CHECKPOINT_NAME
from baselines.ppo import train


@pytest.mark.parametrize("argv, named", [
    (["--workers", "0"], "argument --workers: 0 is not allowed; allowed: a whole number >= 1"),
    (["--max-minutes", "-1"], "argument --max-minutes: -1 is not allowed; allowed: a finite number > 0"),
    (["--max-minutes", "0"], "argument --max-minutes: 0 is not allowed"),
    (["--pop", "1"], "argument --pop: 1 is not allowed"),
    (["--generations", "-2"], "argument --generations: -2 is not allowed"),
    (["--seed", "-1"], "argument --seed: -1 is not allowed"),
    (["--k", "0"], "argument --k: 0 is not allowed"),
    (["--hidden", "0"], "argument --hidden: 0 is not allowed"),
])
def test_evolve_refuses_bad_numbers(argv, named, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        evolve.main(argv + ["--out", str(tmp_path / "run"), "--no-progress"])
    assert exit_info.value.code == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_evolve_refuses_an_output_that_is_a_file_or_cannot_be_written(tmp_path, capsys):
    (tmp_path / "run").write_text("")
    assert evolve.main(["--out", str(tmp_path / "run"), "--no-progress"]) == 2
    assert "--out" in capsys.readouterr().err
    assert evolve.main(["--out", "/proc/robo-arena-run", "--no-progress"]) == 2
    assert "cannot write in /proc" in capsys.readouterr().err


def test_evolve_names_a_bad_track_and_a_lost_checkpoint_in_one_line(tmp_path, capsys):
    assert evolve.main(["--track", "nope", "--out", str(tmp_path / "run"), "--no-progress"]) == 2
    err = capsys.readouterr().err  # race_v0's own check, through the evaluator
    assert err.startswith("evolve: error: track='nope' is not allowed; allowed: one of ") and err.count("\n") == 1
    run = tmp_path / "lost"
    run.mkdir()
    (run / "run.json").write_text("{}")
    assert evolve.main(["--algo", "ga-seed003", "--generations", "1", "--pop", "4", "--max-steps", "10",
                        "--out", str(run), "--no-progress"]) == 2
    assert f"{CHECKPOINT_NAME} is missing" in capsys.readouterr().err


@pytest.mark.parametrize("argv, named", [
    (["--env", "nope"], "argument --env: invalid choice: 'nope'"),
    (["--env-kwargs", "{"], "--env-kwargs '{' is not JSON"),
    (["--env-kwargs", "[1]"], "--env-kwargs '[1]' is a list; allowed: a JSON dict"),
    (["--env-kwargs", '{"n_cars": 99}'], "n_cars=99 is not allowed; allowed: a whole number >= 1 and <= 16"),
    (["--env-kwargs", '{"wheels": 3}'], "wheels"),
    (["--n-envs", "0"], "n_envs=0; must be an integer >= 1"),
    (["--n-envs", "x"], "argument --n-envs: 'x' is not allowed; allowed: a whole number"),
    (["--learning-rate", "nan"], "argument --learning-rate: nan is not allowed; allowed: a finite number"),
    (["--save", "model.pkl"], "--save model.pkl: the extension '.pkl' is not supported; allowed: .zip"),
    (["--save", "/proc/x/model.zip"], "cannot write in /proc"),
    (["--curve", "curve.png"], "allowed: .csv"),
    (["--restart", "car"], "--restart car needs --batched"),
    (["--batched", "--env", "rover_v0"], "--batched runs race_v0 copies"),
    (["--env", "predator_prey_v0", "--role", "nobody"], "role='nobody'"),
])
def test_ppo_train_refuses_every_bad_input_before_training(argv, named, capsys, monkeypatch):
    monkeypatch.setattr(train, "train_ppo", lambda *a, **kw: pytest.fail("training started"))
    with pytest.raises(SystemExit) as exit_info:
        train.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err


def test_arguments_and_options_are_refused_in_one_style():
    """robo_arena.sim.validation: an environment's argument and a command-line option say what
    is allowed in the same words (argparse puts "argument --OPTION: " where the name goes)."""
    import argparse

    from robo_arena.sim.validation import check_int, check_number, number, whole_number

    cases = [(lambda: check_int("workers", 0, 1, 8), lambda: whole_number(1, 8)("0"), "workers=0"),
             (lambda: check_number("rate", 0.0, 0.0, None, False), lambda: number(0.0, False)("0.0"), "rate=0.0")]
    for api, option, named in cases:
        with pytest.raises(ValueError) as refused:
            api()
        with pytest.raises(argparse.ArgumentTypeError) as parsed:
            option()
        assert str(refused.value) == named.split("=")[0] + "=" + str(parsed.value)
        assert str(refused.value).startswith(f"{named} is not allowed; allowed: a ")
    with pytest.raises(TypeError, match=r"workers=2.5 \(float\) is not allowed; allowed: a whole number >= 1"):
        check_int("workers", 2.5, 1)
