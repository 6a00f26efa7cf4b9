"""Methods register themselves: entry points in the group robo_arena.methods fill the harness's
registry, a package outside this repository adds a method that `robo-arena bench` runs, and a
method is refused on a task it does not fit before any work starts."""

from __future__ import annotations

import dataclasses
import json
import textwrap
import warnings

import pytest

from robo_arena.bench import registry
from robo_arena.bench.method_fit import drives
from robo_arena.bench.methods import METHODS
from robo_arena.bench.registry import REGISTRY, check_method, method_entries, register_method
from robo_arena.bench.tasks import RACE_CLEAN_LAPS_V1, get_task
from robo_arena.cli import main
from robo_arena.errors import UserError

PLUGIN = "tiny_arena_plugin"
PLUGIN_SOURCE = '''
"""A third-party package: one method, registered through the robo_arena.methods entry point."""
import numpy as np

from robo_arena.bench.registry import register_method


class FullThrottle:
    """Two cars, full throttle, steering at random: it hits the walls and is charged for it."""

    name = "tiny-full-throttle"

    def train(self, task, monitor, seed):
        env = monitor.make_env(n_cars=2)
        rng = np.random.default_rng(seed)
        while True:
            env.reset(seed=int(rng.integers(2**31)))
            while env.agents:
                env.step({agent: np.array([rng.uniform(-1, 1), 1.0, 0.0], np.float32) for agent in env.agents})


def register():
    register_method("tiny-full-throttle", FullThrottle, envs=["robo_arena.race_v0"],
                    tasks=["race-clean-laps-v0"], description="full throttle, random steering")
'''


def _install_plugin(root, entry_points_txt: str, source: str = PLUGIN_SOURCE) -> None:
    """A package and its ``.dist-info`` (what ``pip install`` leaves) in ``root``."""
    (root / PLUGIN).mkdir()
    (root / PLUGIN / "__init__.py").write_text(source)
    info = root / f"{PLUGIN}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {PLUGIN}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(textwrap.dedent(entry_points_txt))


@pytest.fixture
def plugin_path(tmp_path, monkeypatch):
    """A directory put on sys.path for the test; the registry forgets its plugins afterwards."""
    root = tmp_path / "site"
    root.mkdir()
    monkeypatch.syspath_prepend(str(root))
    yield root
    monkeypatch.undo()
    import sys

    sys.modules.pop(PLUGIN, None)
    REGISTRY.load_plugins(reload=True)


def test_the_repository_methods_come_through_the_entry_point():
    entries = method_entries()
    assert entries["ga-seed003"].origin == "entry point baselines = baselines.registration:register"
    assert entries["bbr"].origin == entries["random"].origin == "robo_arena.bench"
    repository = {
        "bbr", "random", "ga-seed003", "ga-seed003-c5", "rankga-seed000", "rankga-seed000-k1", "rankga-seed000-k2",
        "rankga-seed000-k4", "rankga-seed000-k16", "rankga-seed000-centred", "ga-seed004", "ga-seed004-light",
        "ga-seed004-modular", "coevolution-seed004", "ga-seed002", "ga-seed001-trnn", "ga-seed001-trnn-random",
        "ga-seed001-trnn-total", "ga-seed001-trnn-random-total", "ga-seed001-pnn", "ppo", "ppo-batched",
    }
    assert repository <= set(entries)
    method = registry.make_method("rankga-seed000-k4")  # built from its module only now
    assert method.name == "rankga-seed000-k4" and method.setup.cars_per_race == 4


def test_a_method_from_outside_the_repository_runs_through_robo_arena_bench(plugin_path, tmp_path, capsys):
    _install_plugin(plugin_path, f"""
        [robo_arena.methods]
        tiny = {PLUGIN}:register
        """)
    REGISTRY.load_plugins(reload=True)
    assert main(["list"]) == 0
    assert "tiny-full-throttle: race-clean-laps-v0\n" in capsys.readouterr().out

    results = tmp_path / "results"
    argv = ["bench", "--methods", "tiny-full-throttle", "--seeds", "1", "--budget", "2000", "--out", str(results)]
    assert main(argv) == 0
    assert "| tiny-full-throttle |" in capsys.readouterr().out
    (record,) = [json.loads(line) for line in (results / "results.jsonl").read_text().splitlines()]
    assert record["method"] == "tiny-full-throttle" and record["stop_reason"] == "budget"
    assert record["agent_steps"] >= 2000 and record["cost"] > 0  # the monitor charged its crashes

    # it declared the one task it fits: another is refused before any run
    assert main(["bench", "--methods", "tiny-full-throttle", "--tasks", "race-cars-per-race-v0",
                 "--out", str(tmp_path / "refused")]) == 2
    assert "fits: race-clean-laps-v0" in capsys.readouterr().err
    assert not (tmp_path / "refused").exists()


def test_a_broken_plugin_is_skipped_with_a_warning_that_names_it(plugin_path):
    _install_plugin(plugin_path, f"""
        [robo_arena.methods]
        broken = {PLUGIN}:no_such_function
        """)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        REGISTRY.load_plugins(reload=True)
    assert any("broken" in str(warning.message) and "skipped" in str(warning.message) for warning in caught)
    assert "ga-seed003" in method_entries()  # the others are still there


def test_a_method_on_a_task_it_does_not_fit_is_refused_before_any_work(tmp_path, capsys):
    assert main(["train", "ga-seed004", "--task", "race-clean-laps-v0"]) == 2
    err = capsys.readouterr().err
    assert "method 'ga-seed004' does not train on task race-clean-laps-v0" in err
    assert "ga-seed004 fits: hunt-v0, evade-v0, hunt-v1, evade-v1" in err
    assert "methods for race-clean-laps-v0: bbr, cmaes, dqn, ga-seed003," in err
    assert main(["bench", "--methods", "bbr", "ga-seed002", "--out", str(tmp_path / "results")]) == 2
    assert "ga-seed002 fits: rover-route-v0" in capsys.readouterr().err
    assert not (tmp_path / "results").exists()
    with pytest.raises(UserError, match="random fits: race-clean-laps-v0, race-cars-per-race-v0"):
        check_method("random", get_task("hunt-v0"))
    check_method("ga-seed004", get_task("evade-v0", target=0.5))  # a task variant fits as its task


def test_list_shows_the_tasks_each_method_fits(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "  ga-seed004: hunt-v0, evade-v0, hunt-v1, evade-v1\n" in out
    assert "  ga-seed003: race-clean-laps-v0\n" in out
    assert "  ga-seed001-pnn: phototaxis-v0\n" in out
    assert ("  bbr: race-clean-laps-v0, race-cars-per-race-v0, hunt-v0, evade-v0, rover-route-v0, "
            "phototaxis-v0, hunt-v1, evade-v1, race-cars-per-race-v1, race-clean-laps-v1, race-cars-per-race-v2\n") in out
    assert "  ga-seed003-paper+elite: race-clean-laps-v1\n" in out
    for name in ("rankga-seed000", "rankga-seed000-k4", "rankga-seed000-paper"):  # torcs sensors only
        assert f"  {name}: race-clean-laps-v0, race-cars-per-race-v0, race-cars-per-race-v1, race-cars-per-race-v2\n" in out
    assert ("  random: race-clean-laps-v0, race-cars-per-race-v0, race-cars-per-race-v1, race-clean-laps-v1, "
            "race-cars-per-race-v2\n") in out
    assert ("  ppo: race-clean-laps-v0, race-cars-per-race-v0, hunt-v0, evade-v0, rover-route-v0, phototaxis-v0, "
            "hunt-v1, evade-v1, race-cars-per-race-v1, race-clean-laps-v1, race-cars-per-race-v2\n") in out


def test_a_method_that_cannot_drive_the_tasks_settings_is_refused_naming_them(tmp_path, capsys):
    assert main(["train", "rankga-seed000", "--task", "race-clean-laps-v1"]) == 2
    err = capsys.readouterr().err
    assert ("method 'rankga-seed000' does not train on task race-clean-laps-v1 (sensors fixed: 'lasers7_raw' "
            "(it drives 'torcs')") in err
    methods_for = err.split("methods for race-clean-laps-v1: ")[1]
    assert "ga-seed003-paper, " in methods_for and "ppo-kth" in methods_for and "random" in methods_for
    assert "bbr" in methods_for and "rankga" not in methods_for
    out = tmp_path / "results"
    assert main(["bench", "--tasks", "race-clean-laps-v1", "--methods", "rankga-seed000-paper", "--out", str(out)]) == 2
    assert "sensors fixed: 'lasers7_raw' (it drives 'torcs')" in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(UserError, match="action_type tunable: 'thresholds', 'discrete' \\(it drives 'continuous'\\)"):
        check_method("rankga-seed000", RACE_CLEAN_LAPS_V1)
    # where the task lets a method choose a value it drives, it fits
    lasers7 = dataclasses.replace(RACE_CLEAN_LAPS_V1, id="race-clean-laps-v1[lasers7]",
                                  tunable={**RACE_CLEAN_LAPS_V1.tunable, "sensors": ("lasers7_raw", "lasers7")})
    check_method("bbr", lasers7)
    fitting = [name for name, entry in method_entries().items() if entry.fits(RACE_CLEAN_LAPS_V1)]
    assert "rankga-seed000" not in fitting and "bbr" in fitting  # the BBR reckons its speed on lasers7_raw


def test_a_rule_constrains_only_its_environment_and_named_settings():
    rule = drives("robo_arena.race_v0", sensors=("torcs",))
    assert rule(get_task("race-cars-per-race-v0"))  # fixed torcs
    assert rule(get_task("race-clean-laps-v0"))  # tunable: lasers7 or torcs
    assert not rule(get_task("race-clean-laps-v1"))
    assert rule(get_task("hunt-v0"))  # another environment
    with pytest.raises(UserError, match="drives=\\('torcs',\\) is not allowed"):
        register_method("fresh", object, drives=("torcs",))


def test_registration_refuses_a_taken_or_bad_name_and_bad_environments():
    with pytest.raises(UserError, match="'bbr' is already registered"):
        register_method("bbr", object)
    with pytest.raises(UserError, match="method name 'Hill Climber' is not allowed"):
        register_method("Hill Climber", object)
    with pytest.raises(UserError, match="envs=\\(\\) is not allowed"):
        register_method("fresh", object, envs=[])
    with pytest.raises(UserError, match="is not callable"):
        register_method("fresh", "baselines.harness_methods:ga_seed003")
    assert "fresh" not in method_entries()


def test_the_methods_mapping_registers_and_forgets():
    class Nothing:
        name = "nothing"

    METHODS["nothing"] = Nothing
    try:
        assert method_entries()["nothing"].envs is None  # registered for any environment
        check_method("nothing", "hunt-v0")
        assert isinstance(registry.make_method("nothing"), Nothing)
    finally:
        METHODS.pop("nothing")
    with pytest.raises(UserError, match="unknown method 'nothing'"):
        check_method("nothing")


def test_an_install_without_the_entry_points_says_so():
    empty = registry.MethodRegistry(group="robo_arena.no_such_group")
    with pytest.raises(UserError, match="no package registers methods through the 'robo_arena.no_such_group' entry "
                                        "points: is this repository installed"):
        empty.entry("ga-seed003")
