"""The run store of a results directory: one SQLite table keyed by a hash of each run's settings.

``runs.sqlite`` (stdlib ``sqlite3`` in WAL mode) holds one row per run, keyed by
:func:`run_key`, the SHA-256 of everything that decides the run's result
(:func:`robo_arena.bench.provenance.run_settings`). A process that wants to run a cell first
*claims* it: a row with status ``claimed``, its pid, host and time, inserted in an exclusive
transaction, so concurrent ``robo-arena bench`` processes on one results directory share the
work. A claim whose process has died (same host, pid gone) is taken over. A finished run turns
its row ``done`` and is appended to ``results.jsonl`` in the same transaction; a second record
for a done key is refused. A run recorded ``failed`` is tried again by a later grid.

``results.jsonl`` stays the committed, rebuildable export: the store imports the records of
the export it lacks (committed grids have only the export) and appends the ones the export
lacks. Every line is validated against ``record_schema.json`` on read; errors name
``file:line``. Records written before records carried their key get it computed from their
fields (:func:`legacy_settings`).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import logging
import os
import socket
import sqlite3
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

from robo_arena.errors import UserError

RESULTS_FILE = "results.jsonl"
STORE_FILE = "runs.sqlite"
SCHEMA_FILE = Path(__file__).with_name("record_schema.json")

log = logging.getLogger(__name__)


def _canonical(value):
    """Numbers by value (a target of 1 and of 1.0 are one run), containers recursively."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, dict):
        return {key: _canonical(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(item) for item in value]
    return value


def run_key(settings: dict) -> str:
    """SHA-256 of the canonical JSON of a run's settings."""
    text = json.dumps(_canonical(settings), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


ARRAYS = ("curve", "evaluations")  # the long numeric tables of a grid record


@functools.lru_cache(maxsize=1)
def _validators():
    """The schema's validator, one for everything but the rows of :data:`ARRAYS` (jsonschema
    checks each number on its own: slow for a curve of thousands of points), and those rows'
    schemas (:func:`_rows_fit` checks them)."""
    import copy

    import jsonschema

    schema = json.loads(SCHEMA_FILE.read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    outline = copy.deepcopy(schema)
    tables = {name: outline["$defs"]["run_record"]["properties"][name].pop("items") for name in ARRAYS}
    return cls(schema), cls(outline), tables


def _rows_fit(rows, row_schema: dict) -> bool:
    """``rows`` as the schema's items would have them: arrays of numbers (JSON numbers load as
    int or float; a bool is neither) of the allowed lengths."""
    if not isinstance(rows, list):
        return True  # the outline's own type check reports it
    low, high = row_schema.get("minItems", 0), row_schema.get("maxItems", float("inf"))
    return all(isinstance(row, list) and low <= len(row) <= high and all(type(x) in (int, float) for x in row)
               for row in rows)


def record_problem(record) -> str | None:
    """What makes ``record`` not a result record (None if it is one)."""
    full, outline, tables = _validators()
    errors = outline.iter_errors(record)
    if isinstance(record, dict) and "study" not in record and not all(
            _rows_fit(record.get(name, []), row_schema) for name, row_schema in tables.items()):
        errors = full.iter_errors(record)  # the slow, exact check, for a record that fails anyway
    error = next(iter(sorted(errors, key=lambda e: list(e.absolute_path))), None)
    if error is not None:
        where = "/".join(str(part) for part in error.absolute_path)
        return f"{'field ' + where + ': ' if where else ''}{error.message}"
    if isinstance(record, dict) and "run" in record:
        run = record["run"]
        for name in ("task", "method", "seed", "budget"):
            if run.get(name) != record[name]:
                return f"{name}={record[name]!r} differs from its run settings' {name}={run.get(name)!r}"
        if "key" in record and record["key"] != run_key(run):
            return "key does not match the hash of its run settings"
    return None


def legacy_settings(record: dict) -> dict:
    """The run settings of a record written before records carried them: its task (the task
    id records a target override), budget, method and seed, with the method's and the task's
    settings and the robo-arena version of today."""
    from robo_arena.bench.grid import RunSpec

    base, override, _ = record["task"].partition("[")
    spec = RunSpec(base, record["method"], record["seed"], budget=record["budget"],
                   target=record.get("target") if override else None)
    try:
        return spec.settings()
    except (ValueError, ImportError, KeyError):  # a task or method not registered here
        return {"legacy": [record["task"], record["method"], record["seed"], record["budget"]]}


def record_key(record: dict) -> str:
    """A grid record's key: its own (checked by :func:`record_problem`), else from its fields."""
    if "run" in record:
        return run_key(record["run"])
    return run_key(legacy_settings(record))


def _identity(record: dict):
    """What makes two records of one file the same run, without building any method."""
    if "study" in record:
        return None
    return record.get("key") or ("legacy", record["task"], record["method"], record["seed"], record["budget"])


def read_records(path: str | os.PathLike) -> list[tuple[int, dict]]:
    """``(line number, record)`` of every record of a JSON-lines file, validated.

    A line that is not JSON (a record cut short by a kill) is skipped with a warning; a JSON
    value that is not a record raises :class:`~robo_arena.errors.UserError` naming
    ``file:line`` and what is wrong; a second record of one run is reported and skipped.
    """
    path = Path(path)
    if not path.exists():
        return []
    records, problems, seen = [], [], {}
    with open(path, encoding="utf-8") as handle:
        for number, line in enumerate(handle, 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                log.warning("%s:%d: not JSON (a record cut short by a kill?); skipped, its run is redone", path, number)
                continue
            problem = record_problem(record)
            if problem is not None:
                problems.append(f"{path}:{number}: not a result record: {problem}")
                continue
            identity = _identity(record)
            if identity is not None and identity in seen:
                log.warning("%s:%d: a second record of the run of line %d (%s, %s, seed %s); skipped",
                            path, number, seen[identity], record["task"], record["method"], record["seed"])
                continue
            if identity is not None:
                seen[identity] = number
            records.append((number, record))
    if problems:
        shown = problems[:10] + ([f"... and {len(problems) - 10} more"] if len(problems) > 10 else [])
        raise UserError("\n".join(shown))
    return records


def load_results(results_dir: str | os.PathLike) -> list[dict]:
    """Every record of ``results_dir/results.jsonl`` (see :func:`read_records`)."""
    return [record for _, record in read_records(Path(results_dir) / RESULTS_FILE)]


def append_result(path: str | os.PathLike, result: dict) -> None:
    """Append ``result`` as one JSON line, flushed and fsynced. A last line torn by a kill is
    closed first, so the new record starts a line of its own (the torn line stays, and
    :func:`read_records` skips it)."""
    with open(path, "a+b") as handle:  # appends go to the end whatever the read position
        if handle.tell():
            handle.seek(-1, os.SEEK_END)
            if handle.read(1) != b"\n":
                handle.write(b"\n")
        handle.write((json.dumps(result, sort_keys=True) + "\n").encode("utf-8"))
        handle.flush()
        os.fsync(handle.fileno())


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunStore:
    """The ``runs.sqlite`` of a results directory (see the module docstring)."""

    def __init__(self, results_dir: str | os.PathLike):
        self.dir = Path(results_dir)
        self.export = self.dir / RESULTS_FILE
        self.pid = os.getpid()
        self.host = socket.gethostname()
        self.started = time.time()
        self.db = sqlite3.connect(self.dir / STORE_FILE, timeout=120, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute(
            "CREATE TABLE IF NOT EXISTS runs (key TEXT PRIMARY KEY, status TEXT NOT NULL "
            "CHECK (status IN ('claimed', 'done', 'failed')), pid INTEGER, host TEXT, at REAL, "
            "record TEXT, reason TEXT)"
        )

    def close(self) -> None:
        self.db.close()

    @contextlib.contextmanager
    def exclusive(self) -> Iterator[None]:
        """One transaction that no other process's write can interleave with."""
        self.db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            self.db.execute("ROLLBACK")
            raise
        self.db.execute("COMMIT")

    def _row(self, key: str):
        return self.db.execute("SELECT status, pid, host, at FROM runs WHERE key = ?", (key,)).fetchone()

    def sync(self) -> None:
        """Import the export's records the store lacks; append to the export the done runs it lacks."""
        with self.exclusive():
            in_export = set()
            for _, record in read_records(self.export):
                if "study" in record:
                    continue
                key = record_key(record)
                in_export.add(key)
                row = self._row(key)
                if row is None or row[0] != "done":
                    self.db.execute("INSERT OR REPLACE INTO runs (key, status, at, record) VALUES (?, 'done', ?, ?)",
                                    (key, time.time(), json.dumps(record, sort_keys=True)))
            for key, text in self.db.execute("SELECT key, record FROM runs WHERE status = 'done'").fetchall():
                if key not in in_export:
                    append_result(self.export, json.loads(text))

    def claim(self, key: str) -> str:
        """``"claimed"`` (this process runs it now), ``"done"``, or ``"busy"`` (a live process
        runs it)."""
        with self.exclusive():
            row = self._row(key)
            if row is not None:
                status, pid, host, at = row
                if status == "done":
                    return "done"
                if status == "claimed" and not (host == self.host and not _alive(pid)):
                    return "busy"
                if status == "failed" and at >= self.started:
                    return "busy"  # failed during this grid: a later grid tries again
            self.db.execute("INSERT OR REPLACE INTO runs (key, status, pid, host, at) VALUES (?, 'claimed', ?, ?, ?)",
                            (key, self.pid, self.host, time.time()))
            return "claimed"

    def record(self, key: str, record: dict) -> bool:
        """Store and export the finished run ``key``; False (and nothing written) if it is done already."""
        if record.get("key") != key:
            raise ValueError(f"record of key {record.get('key')!r} given for run {key}")
        text = json.dumps(record, sort_keys=True)
        record = json.loads(text)  # validated as it will be read
        problem = record_problem(record)
        if problem is not None:
            raise ValueError(f"run {key}: not a result record: {problem}")
        with self.exclusive():
            row = self._row(key)
            if row is not None and row[0] == "done":
                log.warning("run %s (%s, %s, seed %s) is recorded already; the second record is refused",
                            key[:12], record["task"], record["method"], record["seed"])
                return False
            self.db.execute("INSERT OR REPLACE INTO runs (key, status, pid, host, at, record) "
                            "VALUES (?, 'done', ?, ?, ?, ?)", (key, self.pid, self.host, time.time(), text))
            append_result(self.export, record)
        return True

    def fail(self, key: str, reason: str) -> None:
        with self.exclusive():
            self.db.execute("UPDATE runs SET status = 'failed', reason = ?, at = ? WHERE key = ? AND status = 'claimed'",
                            (reason, time.time(), key))

    def release(self, keys: Iterable[str]) -> None:
        """Give up this process's claims of ``keys`` (runs it did not finish)."""
        with self.exclusive():
            for key in keys:
                self.db.execute("DELETE FROM runs WHERE key = ? AND status = 'claimed' AND pid = ? AND host = ?",
                                (key, self.pid, self.host))

    def status(self, key: str) -> str | None:
        row = self._row(key)
        return None if row is None else row[0]

    def failures(self, keys: Iterable[str]) -> dict[str, str]:
        wanted = set(keys)
        rows = self.db.execute("SELECT key, reason FROM runs WHERE status = 'failed'").fetchall()
        return {key: reason for key, reason in rows if key in wanted}

    def records(self, keys: Iterable[str]) -> list[dict]:
        """The done records of ``keys``, in the order of ``keys``."""
        out = []
        for key in keys:
            row = self.db.execute("SELECT record FROM runs WHERE key = ? AND status = 'done'", (key,)).fetchone()
            if row is not None:
                out.append(json.loads(row[0]))
        return out
