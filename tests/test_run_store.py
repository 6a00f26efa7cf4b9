"""The run store: keys of everything that decides a run, claims shared by concurrent grids,
validated records, provenance, output checks before compute, dead workers, Dask without HTTP."""

import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robo_arena.bench import store as store_module
from robo_arena.bench.grid import RunSpec, run_grid, run_one
from robo_arena.bench.methods import METHODS, BBRMethod
from robo_arena.bench.report import write_report
from robo_arena.bench.store import RunStore, load_results, record_problem
from robo_arena.cli import main
from robo_arena.errors import UserError

ROOT = Path(__file__).resolve().parent.parent
QUICK = dict(budget=3000, target=1)
TASK = "race-clean-laps-v0"


def _lines(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]


def _comparable(records):
    return sorted((r["task"], r["method"], r["seed"], r["budget"], r["cost"], r["solved"], r["env_steps"],
                   r["agent_steps"], json.dumps(r["curve"]), r["key"]) for r in records)


# --- keys -----------------------------------------------------------------------------------

def test_the_key_covers_budget_seed_target_and_method_settings(monkeypatch):
    base = RunSpec(TASK, "bbr", 0, **QUICK)
    others = [RunSpec(TASK, "bbr", 0, budget=6000, target=1), RunSpec(TASK, "bbr", 1, **QUICK),
              RunSpec(TASK, "bbr", 0, budget=3000, target=2), RunSpec(TASK, "random", 0, **QUICK)]
    assert len({base.key(), *(spec.key() for spec in others)}) == 5
    default = RunSpec(TASK, "bbr", 0, target=1)
    assert default.key() == RunSpec(TASK, "bbr", 0, budget=default.make_task().budget, target=1).key()
    before = base.key()
    monkeypatch.setitem(METHODS, "bbr", lambda: BBRMethod(n_cars=2))  # same name, other settings
    assert RunSpec(TASK, "bbr", 0, **QUICK).key() != before
    assert base.settings()["method_config"]["n_cars"] == 2


def test_a_method_named_twice_runs_once(tmp_path):
    specs = [RunSpec(TASK, method, seed, **QUICK) for method in ("bbr", "bbr") for seed in (0, 1)]
    records = run_grid(specs, tmp_path, progress=False)
    assert sorted(r["seed"] for r in records) == [0, 1]
    assert len(_lines(tmp_path)) == 2
    assert main(["bench", "--methods", "bbr", "bbr", "--seeds", "2", "--out", str(tmp_path), "--target", "1",
                 "--budget", "3000"]) == 0
    assert len(_lines(tmp_path)) == 2  # nothing run again


def test_a_changed_budget_runs_anew_and_the_report_keeps_budgets_apart(tmp_path):
    first = run_grid([RunSpec(TASK, "random", s, budget=3000, target=1) for s in (0, 1)], tmp_path, progress=False)
    second = run_grid([RunSpec(TASK, "random", s, budget=4000, target=1) for s in (0, 1)], tmp_path, progress=False)
    assert [r["budget"] for r in first] == [3000, 3000] and [r["budget"] for r in second] == [4000, 4000]
    assert len(_lines(tmp_path)) == 4
    report = write_report(tmp_path).read_text()
    assert "## race-clean-laps-v0[target=1], budget 3,000" in report
    assert "## race-clean-laps-v0[target=1], budget 4,000" in report
    rows = [line for line in report.splitlines() if line.startswith("| random |")]
    assert len(rows) == 2 and all(row.split(" | ")[1] == "2" for row in rows)  # 2 runs each, not 4


def test_a_cost_budget_is_a_run_of_its_own_and_the_report_keeps_it_apart(tmp_path):
    task = "race-clean-laps-v1"  # the attempts rule: random cars fail within the budget
    plain = run_grid([RunSpec(task, "random", 0, budget=3000, target=1)], tmp_path, progress=False)
    capped = run_grid([RunSpec(task, "random", 0, budget=3000, target=1, cost_budget=5)], tmp_path, progress=False)
    assert "cost_budget" not in plain[0] and plain[0]["stop_reason"] == "budget"
    assert capped[0]["cost_budget"] == 5 and capped[0]["stop_reason"] == "cost_budget"
    assert 5 <= capped[0]["cost"] < plain[0]["cost"] and capped[0]["agent_steps"] < plain[0]["agent_steps"]
    report = write_report(tmp_path).read_text()
    assert "## race-clean-laps-v1[target=1], budget 3,000, cost budget 5\n" in report
    assert "## race-clean-laps-v1[target=1], budget 3,000\n" in report


# --- concurrent grids on one --out (issue 27, must show 2) ------------------------------------

def test_two_bench_processes_on_one_out_share_the_work(tmp_path):
    out = tmp_path / "grid"
    argv = [sys.executable, "-m", "robo_arena.cli", "bench", "--methods", "bbr", "random", "--seeds", "3",
            "--target", "1", "--budget", "4000", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    processes = [subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
                 for _ in range(2)]
    for process in processes:
        _, err = process.communicate(timeout=600)
        assert process.returncode == 0, err.decode()
    records = _lines(out)
    assert len(records) == 6 and len({r["key"] for r in records}) == 6  # one record per run
    assert sorted((r["method"], r["seed"]) for r in records) == [(m, s) for m in ("bbr", "random") for s in range(3)]
    report = (out / "report.md").read_text()
    assert "6 runs from" in report
    rows = [line for line in report.splitlines() if line.startswith(("| bbr |", "| random |"))]
    assert len(rows) == 2 and all(row.split(" | ")[1] == "3" for row in rows)
    assert write_report(out).read_text() == report  # the report is that of every record
    with sqlite3.connect(out / "runs.sqlite") as db:
        assert db.execute("SELECT status, COUNT(*) FROM runs GROUP BY status").fetchall() == [("done", 6)]


def test_a_claim_of_a_dead_process_is_taken_over_and_a_live_one_is_not(tmp_path):
    store = RunStore(tmp_path)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    for key, pid in (("a" * 64, dead.pid), ("b" * 64, os.getppid())):
        store.db.execute("INSERT INTO runs (key, status, pid, host, at) VALUES (?, 'claimed', ?, ?, 0)",
                         (key, pid, socket.gethostname()))
    assert store.claim("a" * 64) == "claimed"
    assert store.claim("b" * 64) == "busy"
    store.close()


# --- records: schema, file:line, duplicates, provenance ---------------------------------------

BAD_LINES = ["null", "[1, 2]", '{"x": 1}', "COST", "CURVE"]


@pytest.mark.parametrize("bad", BAD_LINES)
def test_a_line_that_is_not_a_record_names_file_and_line(tmp_path, bad):
    specs = [RunSpec(TASK, "bbr", s, **QUICK) for s in (0, 1)]
    run_grid(specs[:1], tmp_path, progress=False)
    path = tmp_path / "results.jsonl"
    good = path.read_text()
    if bad == "COST":
        bad = json.dumps({**json.loads(good), "cost": "many"})
    elif bad == "CURVE":
        record = json.loads(good)
        bad = json.dumps({**record, "curve": record["curve"][:-1] + [[1, 2, "3"]]})
    path.write_text(good + bad + "\n")
    with pytest.raises(UserError, match=rf"{path}:2: not a result record"):
        load_results(tmp_path)
    with pytest.raises(UserError, match=rf"{path}:2:"):
        run_grid(specs, tmp_path, progress=False)
    assert main(["report", str(tmp_path)]) == 2


def test_a_bogus_record_with_a_runs_key_never_makes_bench_skip_that_run(tmp_path):
    specs = [RunSpec(TASK, "bbr", s, **QUICK) for s in (0, 1)]
    run_grid(specs[:1], tmp_path, progress=False)
    path = tmp_path / "results.jsonl"
    record = json.loads(path.read_text())
    forged = {**record, "key": specs[1].key()}  # seed 0's result under seed 1's key
    assert "key does not match" in record_problem(forged)
    retagged = {**record, "seed": 1}  # seed 0's settings, claiming to be seed 1
    assert "differs from its run settings" in record_problem(retagged)
    for bogus in (forged, retagged):
        path.write_text(json.dumps(record) + "\n" + json.dumps(bogus) + "\n")
        with pytest.raises(UserError, match=rf"{path}:2:"):
            run_grid(specs, tmp_path, progress=False)
    path.write_text(json.dumps(record) + "\n")
    assert sorted(r["seed"] for r in run_grid(specs, tmp_path, progress=False)) == [0, 1]


def test_a_second_record_of_a_run_is_reported_on_read_and_refused_on_write(tmp_path, caplog):
    spec = RunSpec(TASK, "bbr", 0, **QUICK)
    run_grid([spec], tmp_path, progress=False)
    path = tmp_path / "results.jsonl"
    path.write_text(path.read_text() * 2)
    assert len(load_results(tmp_path)) == 1
    assert f"{path}:2: a second record of the run of line 1" in caplog.text
    store = RunStore(tmp_path)
    assert store.record(spec.key(), load_results(tmp_path)[0]) is False
    store.close()
    assert len(path.read_text().splitlines()) == 2  # nothing appended


def test_every_record_carries_provenance_and_its_full_configuration():
    from robo_arena.bench.provenance import git_revision

    git_revision.cache_clear()  # HEAD as of now, not as of an earlier test in this process
    record = run_one(RunSpec(TASK, "bbr", 0, **QUICK))
    assert record_problem(json.loads(json.dumps(record))) is None
    packages = record["provenance"]["packages"]
    assert {"robo-arena", "numpy", "pymunk"} <= set(packages) and packages["numpy"] == np.__version__
    revision = record["provenance"]["git_revision"]
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    assert revision is not None and revision.startswith(head)
    assert record["provenance"]["platform"]["python"] == record["python"]
    run = record["run"]
    assert run["method_config"] == {"type": "robo_arena.bench.reference_methods:BBRMethod", "n_cars": 1}
    assert run["task_config"]["env_kwargs"]["track"] == "circuit" and run["budget"] == 3000
    assert record["key"] == store_module.run_key(run)


def test_git_revision_is_none_outside_a_checkout(tmp_path):
    from robo_arena.bench import provenance

    copy = tmp_path / "provenance.py"
    shutil.copy(provenance.__file__, copy)
    namespace = {"__file__": str(copy), "__name__": "copied"}
    exec(compile(copy.read_text(), str(copy), "exec"), namespace)
    assert namespace["git_revision"]() is None


def test_committed_records_without_keys_load_and_are_not_rerun(tmp_path):
    published = ROOT / "results" / "published" / "race-clean-laps-v0" / "results.jsonl"
    # the grid's records from before records carried their key (later cells there have keys)
    legacy = [line for line in published.read_text().splitlines() if line and "key" not in json.loads(line)]
    (tmp_path / "results.jsonl").write_text("\n".join(legacy) + "\n")
    before = (tmp_path / "results.jsonl").read_bytes()
    old = load_results(tmp_path)
    assert old and all("key" not in r for r in old)
    bbr = next(r for r in old if r["method"] == "bbr")
    spec = RunSpec(TASK, "bbr", bbr["seed"], budget=bbr["budget"], target=bbr["target"])
    [record] = run_grid([spec], tmp_path, progress=False)  # found in the export: nothing runs
    assert record == bbr
    assert (tmp_path / "results.jsonl").read_bytes() == before
    (tmp_path / "runs.sqlite").unlink()  # the store is rebuilt from the export
    assert run_grid([spec], tmp_path, progress=False) == [bbr]


# --- output paths before compute --------------------------------------------------------------

def _bench(out) -> list[str]:
    return ["bench", "--methods", "bbr", "--seeds", "1", "--target", "1", "--budget", "3000", "--out", str(out)]


def test_an_output_that_is_a_file_fails_before_any_run(tmp_path, capsys):
    file = tmp_path / "file"
    file.write_text("x")
    assert main(_bench(file)) == 2
    assert "--out" in capsys.readouterr().err and file.read_text() == "x"
    assert main(_bench(file / "below")) == 2
    assert "is a file" in capsys.readouterr().err
    (tmp_path / "grid" / "report.md").mkdir(parents=True)
    assert main(_bench(tmp_path / "grid")) == 2
    assert "report.md there is a directory" in capsys.readouterr().err
    assert not (tmp_path / "grid" / "results.jsonl").exists()  # nothing ran


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes into read-only directories")
def test_a_read_only_output_fails_before_any_run(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    try:
        assert main(_bench(folder)) == 2
        assert "cannot write" in capsys.readouterr().err
    finally:
        folder.chmod(0o755)


def test_scheduler_needs_the_dask_executor(tmp_path, capsys):
    assert main(_bench(tmp_path) + ["--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "--scheduler tcp://127.0.0.1:1 needs --executor dask" in capsys.readouterr().err


# --- a dead pool worker (issue 27, must show 3) -----------------------------------------------

class KillsItsWorker(BBRMethod):
    """The BBR, but the first run (guarded by a marker file) SIGKILLs its own worker process;
    with ``always`` every run does."""

    name = "kills-its-worker"

    def __init__(self, marker: str, always: bool = False):
        super().__init__()
        self.marker = marker
        self.always = always

    def train(self, task, monitor, seed):
        if self.always or not os.path.exists(self.marker):
            Path(self.marker).touch()
            os.kill(os.getpid(), signal.SIGKILL)
        return super().train(task, monitor, seed)


def test_a_killed_pool_worker_costs_no_run_and_changes_no_result(tmp_path, monkeypatch):
    marker = tmp_path / "killed-once"
    monkeypatch.setitem(METHODS, "kills-its-worker", lambda: KillsItsWorker(str(marker)))
    specs = [RunSpec(TASK, method, seed, **QUICK) for method in ("kills-its-worker", "bbr") for seed in (0, 1, 2)]
    killed = run_grid(specs, tmp_path / "killed", executor="process", n_workers=2, progress=False)
    assert marker.exists()  # a worker did die
    assert len(killed) == 6 and len(_lines(tmp_path / "killed")) == 6
    whole = run_grid(specs, tmp_path / "whole", executor="serial", progress=False)  # marker set: no kill
    assert _comparable(killed) == _comparable(whole)


def test_a_run_that_kills_every_worker_is_recorded_failed_and_the_grid_finishes(tmp_path, monkeypatch, caplog):
    monkeypatch.setitem(METHODS, "kills-its-worker", lambda: KillsItsWorker(str(tmp_path / "m"), always=True))
    specs = [RunSpec(TASK, "kills-its-worker", 0, **QUICK)] + [RunSpec(TASK, "bbr", s, **QUICK) for s in (0, 1)]
    records = run_grid(specs, tmp_path, executor="process", n_workers=2, progress=False)
    assert sorted((r["method"], r["seed"]) for r in records) == [("bbr", 0), ("bbr", 1)]
    store = RunStore(tmp_path)
    [reason] = store.failures([specs[0].key()]).values()
    store.close()
    assert "worker process died" in reason and "failed" in caplog.text


# --- executors --------------------------------------------------------------------------------

def test_one_executor_module_serves_grids_and_evolution():
    import baselines.evaluation.executors as evolution
    import robo_arena.bench.executors as bench

    for name in ("make_executor", "SerialExecutor", "DaskExecutor", "n_workers_of", "KINDS"):
        assert getattr(evolution, name) is getattr(bench, name)


def _refused(port: int) -> bool:
    with socket.socket() as sock:
        sock.settimeout(5)
        try:
            sock.connect(("127.0.0.1", port))
        except ConnectionRefusedError:
            return True
    return False


def test_the_local_dask_cluster_serves_no_http_and_an_existing_one_runs_a_grid(tmp_path):
    pytest.importorskip("distributed")
    from robo_arena.bench.executors import local_cluster

    cluster, client = local_cluster(2)
    try:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        ports = [cluster.scheduler.http_server.port, *client.run(lambda dask_worker: dask_worker.http_server.port).values()]
        assert len(ports) == 3 and all(_refused(port) for port in ports)
        specs = [RunSpec(TASK, "bbr", s, **QUICK) for s in (0, 1)]
        on_cluster = run_grid(specs, tmp_path / "dask", executor="dask", scheduler=cluster.scheduler_address,
                              progress=False)
        assert _comparable(on_cluster) == _comparable(run_grid(specs, tmp_path / "serial", progress=False))
        assert client.scheduler_info()["workers"]  # the grid left the cluster it did not start running
    finally:
        client.close()
        cluster.close()
