"""benchmarks/harness_fitness_curve.py records a grid cell's fitness without changing the run."""

import importlib.util
from pathlib import Path

import pytest

from robo_arena.bench.grid import RunSpec, run_one

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "harness_fitness_curve.py"


def _script():
    spec = importlib.util.spec_from_file_location("harness_fitness_curve", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_recorded_run_is_the_grid_run_and_its_rows_are_per_generation():
    recorded, rows = _script().run("ga-seed003", "race-clean-laps-v0", 0, 8000, 1)
    plain = run_one(RunSpec("race-clean-laps-v0", "ga-seed003", 0, budget=8000, target=1))
    for key in ("cost", "agent_steps", "env_steps", "episodes", "curve"):
        assert recorded[key] == plain[key]
    assert len(rows) >= 3 and [row[0] for row in rows] == list(range(len(rows)))  # one row a tell
    assert [row[1] for row in rows] == list(range(len(rows)))  # the GA tells once a generation
    for previous, row in zip(rows, rows[1:]):
        assert row[2] > previous[2] and row[3] >= previous[3]  # agent-steps and cost only grow
    assert all(best >= mean >= worst for *_, best, mean, worst in rows)
    assert rows[-1][2] <= recorded["agent_steps"]  # the generation running at the stop is not told


def test_rankga_rows_are_half_a_generation_apart(tmp_path):
    script = _script()
    _, rows = script.run("rankga-seed000", "race-clean-laps-v0", 0, 40_000, 1)
    assert [row[1] for row in rows[:3]] == [0.0, 0.5, 1.0]  # init, recombination, mutation
    script.plot(rows, "title", 441.5, True, tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 10_000


def test_only_neuro_evolution_methods_are_recorded():
    with pytest.raises(SystemExit, match="not a race neuro-evolution method"):
        _script().run("ppo", "race-clean-laps-v0", 0, 2000, 1)
