"""generalisation-v0 (baselines.studies.generalisation): records, splits, determinism, resume."""

import json

import pytest

from baselines.studies import generalisation as study

GENERATIONS, N_TEST = 2, 2


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    out = tmp_path_factory.mktemp("generalisation")
    result = study.run_study(out, seeds=1, generations=GENERATIONS, n_test=N_TEST, progress=False)
    return out, result


def _strip(record):
    return {key: value for key, value in record.items() if key != "wall_time"}


def test_record_structure(records):
    _, result = records
    assert sorted((r["train"], r["seed"]) for r in result) == [("bbr", 0), ("circuit", 0), ("random", 0)]
    for record in result:
        assert record["study"] == "generalisation-v0"
        assert isinstance(record["wall_time"], float) and record["wall_time"] > 0
        assert set(record["test"]) == {"circuit", "random-heldout"}
        for entry in record["test"].values():
            assert len(entry["seeds"]) == len(entry["lap_fraction"]) == len(entry["clean_lap"]) == N_TEST
            assert all(0.0 <= f <= 1.0 for f in entry["lap_fraction"])
            assert all(isinstance(c, bool) for c in entry["clean_lap"])
            # a clean lap is a whole lap
            assert all(f == 1.0 for f, c in zip(entry["lap_fraction"], entry["clean_lap"]) if c)
        if record["train"] == "bbr":
            assert record["generations"] == 0 and record["train_agent_steps"] == 0
        else:
            assert record["generations"] == GENERATIONS
            assert len(record["train_track_seeds"]) == len(record["train_best"]) == GENERATIONS
            # at least one step of 10 cars a generation
            assert record["train_agent_steps"] >= 10 * GENERATIONS
        assert record["test"]["circuit"]["seeds"] == list(range(N_TEST))


def test_heldout_seeds_disjoint_from_train_split(records):
    _, result = records
    heldout = set(study.test_seeds("random-heldout", 20))
    assert heldout.isdisjoint(study.TRAIN_SPLIT)
    assert heldout == set(range(10_000, 10_020))
    for record in result:
        seeds = record["test"]["random-heldout"]["seeds"]
        assert seeds == list(range(10_000, 10_000 + N_TEST))
        if record["train"] == "random":
            assert all(s in study.TRAIN_SPLIT for s in record["train_track_seeds"])
            assert set(record["train_track_seeds"]).isdisjoint(seeds)
    # held-out tracks really are different tracks (different lengths)
    lengths = result[0]["test"]["random-heldout"]["track_length"]
    assert len(set(lengths)) == N_TEST


def test_same_seed_same_record(records):
    _, result = records
    first = next(r for r in result if r["train"] == "random")
    again = json.loads(json.dumps(study.run_one("random", 0, GENERATIONS, N_TEST), sort_keys=True))
    assert _strip(again) == _strip(first)


def test_resume_skips_finished_pairs(records):
    out, result = records
    lines_before = (out / "results.jsonl").read_text().splitlines()
    again = study.run_study(out, seeds=1, generations=GENERATIONS, n_test=N_TEST, progress=False)
    lines_after = (out / "results.jsonl").read_text().splitlines()
    assert lines_after == lines_before  # nothing re-run, nothing appended
    keys = [(r["train"], r["seed"]) for r in map(json.loads, lines_after)]
    assert len(keys) == len(set(keys)) == 3
    assert [_strip(r) for r in again] == [_strip(r) for r in result]


def test_resume_ignores_torn_line_and_reruns_it(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_text('{"study": "generalisation-v0", "train": "bbr", "se')  # killed mid-write
    result = study.run_study(tmp_path, seeds=1, generations=1, n_test=1, conditions=("circuit",), progress=False)
    assert sorted(r["train"] for r in result) == ["bbr", "circuit"]
    assert len(study.run_study(tmp_path, seeds=1, generations=1, n_test=1, conditions=("circuit",),
                               progress=False)) == 2


def test_bbr_reference_drives_circuit_cleanly(records):
    _, result = records
    bbr = next(r for r in result if r["train"] == "bbr")
    assert bbr["test"]["circuit"]["lap_fraction"] == [1.0] * N_TEST
    assert bbr["test"]["circuit"]["clean_lap"] == [True] * N_TEST
    # with the training time per metre it also completes the first held-out tracks
    assert bbr["test"]["random-heldout"]["clean_lap"] == [True] * N_TEST


def test_mixed_protocol_in_one_out_raises(records):
    out, _ = records
    with pytest.raises(ValueError, match="generations"):
        study.run_study(out, seeds=1, generations=GENERATIONS + 1, n_test=N_TEST, progress=False)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(seeds=0), "seeds"),
        (dict(seeds=[]), "seeds"),
        (dict(seeds=[1, 1]), "seeds"),
        (dict(seeds=[-1]), "seeds"),
        (dict(seeds="3"), "seeds"),
        (dict(generations=0), "generations"),
        (dict(generations=2.5), "generations"),
        (dict(n_test=0), "n_test"),
        (dict(n_test=True), "n_test"),
        (dict(conditions=("oval",)), "conditions"),
        (dict(conditions=()), "conditions"),
        (dict(conditions=("bbr",)), "conditions"),
    ],
)
def test_bad_arguments_raise(tmp_path, kwargs, name):
    arguments = {**dict(seeds=1, generations=1, n_test=1, progress=False), **kwargs}
    with pytest.raises(ValueError, match=name):
        study.run_study(tmp_path, **arguments)
    assert not (tmp_path / "results.jsonl").exists()


def test_cli_reports_bad_argument(capsys):
    with pytest.raises(SystemExit) as exit_info:
        study.main(["--generations", "0", "--out", "unused"])
    assert exit_info.value.code == 2
    assert "generations=0" in capsys.readouterr().err


def test_test_seeds_rejects_unknown_set():
    with pytest.raises(ValueError, match="test_set"):
        study.test_seeds("oval", 2)
