"""Evolution-run checkpoints (baselines/evaluation/runner.py): every damage gives one UserError
naming the file and what is wrong, a lost checkpoint.npz is not a silent restart, and a resume
with any changed setting (the population size included) is refused naming it (issue 27)."""

import json
import shutil
import zipfile

import numpy as np
import pytest

from baselines.evaluation import RaceEvaluator, run_evolution
from baselines.evaluation.runner import CHECKPOINT_NAME, SUMMARY_NAME
from baselines.evolution import GA
from baselines.evolution.base import load_checkpoint, save_checkpoint
from robo_arena.errors import UserError


def evaluator(**kw):
    return RaceEvaluator(**{**dict(k=4, max_steps=60, max_laps=1, stall_steps=20), **kw})


def algorithm(pop_size=4, ev=None):
    return GA.preset("seed003", (ev or evaluator()).n_params, np.random.default_rng(0), pop_size=pop_size)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A run directory after one generation."""
    folder = tmp_path_factory.mktemp("run")
    run_evolution(algorithm(), evaluator(), 1, seed=0, checkpoint_dir=folder, progress=False)
    return folder


@pytest.fixture
def run_dir(finished, tmp_path):
    copy = tmp_path / "run"
    shutil.copytree(finished, copy)
    return copy


def resume(folder, **kw):
    ev = kw.pop("ev", evaluator())
    return run_evolution(kw.pop("algo", None) or algorithm(ev=ev), ev, 2, seed=kw.pop("seed", 0),
                         checkpoint_dir=folder, progress=False)


def _rewrite(path, change):
    d = load_checkpoint(path)
    change(d)
    save_checkpoint(path, d)


def _flip_byte(path, where):
    data = bytearray(path.read_bytes())
    data[where(len(data))] ^= 0x40
    path.write_bytes(bytes(data))


DAMAGES = {
    "empty": (lambda p: p.write_bytes(b""), "empty"),
    "truncated": (lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]), "damaged"),
    "not-a-zip": (lambda p: p.write_bytes(b"not an npz at all"), "damaged"),
    "bit-flipped-middle": (lambda p: _flip_byte(p, lambda n: n // 2), "damaged"),
    "bit-flipped-end": (lambda p: _flip_byte(p, lambda n: n - 30), "damaged"),
    "missing-key": (lambda p: _rewrite(p, lambda d: d.pop("counters")), "'counters' is missing"),
    "missing-curve": (lambda p: _rewrite(p, lambda d: d["curve"].pop("best")), "curve\\['best'\\]"),
    "wrong-genome-shape": (lambda p: _rewrite(p, lambda d: d["hall_of_fame"].update(
        genomes=d["hall_of_fame"]["genomes"][:, :5])), "genomes have shape"),
    "short-curve": (lambda p: _rewrite(p, lambda d: d["curve"].update(wall_s=np.zeros(0))), "numbers of generations"),
    "wrong-population-shape": (lambda p: _rewrite(p, lambda d: _break_population(d)), "population has shape"),
    "wrong-population-size": (lambda p: _rewrite(p, lambda d: d["algorithm"].update(
        population=d["algorithm"]["population"][:2])), "population has 2 genomes"),
    "garbage-rng-state": (lambda p: _rewrite(p, lambda d: d["algorithm"].update(
        rng_state={"bit_generator": "PCG64", "state": "garbage"})), "algorithm state is damaged"),
    "member-missing": (lambda p: _drop_member(p), "damaged"),
}


def _break_population(d):
    d["algorithm"]["population"] = d["algorithm"]["population"][:, :3]


def _drop_member(path):
    with zipfile.ZipFile(path) as z:
        members = {name: z.read(name) for name in z.namelist()}
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members.items():
            if name != "a0.npy":
                z.writestr(name, data)


@pytest.mark.parametrize("damage", DAMAGES)
def test_every_damage_is_one_user_error_naming_the_file(run_dir, damage):
    spoil, what = DAMAGES[damage]
    path = run_dir / CHECKPOINT_NAME
    spoil(path)
    with pytest.raises(UserError, match=what) as excinfo:
        resume(run_dir)
    assert str(path) in str(excinfo.value)


def test_lost_checkpoint_beside_run_json_is_refused(run_dir):
    (run_dir / CHECKPOINT_NAME).unlink()
    with pytest.raises(UserError, match=f"{SUMMARY_NAME} records a run but .*{CHECKPOINT_NAME} is missing"):
        resume(run_dir)
    assert json.loads((run_dir / SUMMARY_NAME).read_text())["generation"] == 1  # nothing overwritten


@pytest.mark.parametrize("change, words", [
    (dict(algo=algorithm(pop_size=6)), ["pop_size: 4 in the checkpoint, 6 now"]),
    (dict(seed=1), ["seed: 0 in the checkpoint, 1 now"]),
    (dict(ev=evaluator(max_steps=61)), ["evaluator.max_steps: 60 in the checkpoint, 61 now"]),
])
def test_resume_refuses_a_changed_setting_naming_it(run_dir, change, words):
    with pytest.raises(UserError, match="another run") as excinfo:
        resume(run_dir, **change)
    for word in words:
        assert word in str(excinfo.value)


def test_resume_with_the_same_settings_continues(run_dir):
    result = resume(run_dir)
    assert result.resumed_from == 1 and result.generation == 2


def test_checkpoints_are_never_unpickled(run_dir, monkeypatch):
    seen = []
    real_load = np.load
    monkeypatch.setattr(np, "load", lambda *a, **kw: seen.append(kw.get("allow_pickle")) or real_load(*a, **kw))
    resume(run_dir)
    assert seen and all(flag is False for flag in seen)
