"""generalisation-v0: does a driver evolved on one track drive on tracks it has never seen?

Protocol
--------
Setup: seed 003's GA exactly as :func:`baselines.harness_methods.ga_seed003` builds it:
``lasers7`` sensors, discrete actions, automatic gearbox, a ``FeedForward(8, (64, 64), 2)``
network read through ``race_discrete_actions``, ``GA.preset("seed003")`` with a population of
10. A generation is one race of its 10 genomes, one car each, as ghost cars
(``car_collisions=False``, ``crash="destroy"``, ``max_laps=1``, ``max_steps=1200``), with the
harness's race loop (``NeuroEvolutionMethod.race``, including its stall rule: the race ends
when no car has gained 1 m in 5 s). Fitness is the distance driven, capped at one lap.

Training conditions (one run per seed; everything is drawn from ``np.random.default_rng(seed)``,
so a seed gives the same record every time, wall time aside):

* ``"circuit"``: every generation races on ``track="circuit"`` (441 m, with a hairpin) with a
  reset seed drawn from the run's generator.
* ``"random"``: every generation races on a ``track="random"`` track whose reset seed (the
  track's identity) is drawn uniformly from the TRAIN split ``range(0, 50)``.

Test, after ``generations`` generations: the GA's best genome so far (``best_genome``) drives
ALONE (``n_cars=1``, same sensors/actions/crash rules) on

* ``"circuit"``: reset seeds ``0 .. n_test-1`` (note: the circuit with the grid start has no
  random start state and no sensor noise, so these repeats are identical drives);
* ``"random-heldout"``: ``track="random"`` with reset seeds ``range(10_000, 10_000 + n_test)``,
  disjoint from the train split.

A test drive gets the training time per metre: ``max_steps = ceil(1200 * max(1, L / L_circuit))``
control steps for a track of length ``L`` (random tracks are 0.5-1.2 km; with a flat 1200 steps
even the reference driver runs out of time on the long ones). Per test track the record keeps
``lap_fraction = min(distance / L, 1)`` (distance along the centreline from the grid, so a car
that crashes within the last few metres before the line can score 1.0) and ``clean_lap`` (the
lap was completed without a crash), plus the track length and step limit.

Reference: the hand-coded BBR driver (:class:`baselines.bbr.race.RaceBBR`) drives the same test
tracks, as condition ``"bbr"`` (no training; one record, seed 0, generations 0).

Records: one JSON line per (train condition, seed) in ``OUT/results.jsonl``, appended (flushed
and fsynced) as each run finishes; a re-run skips the (train, seed) pairs already there (a torn
last line is ignored)::

    {"study": "generalisation-v0", "train": "circuit" | "random" | "bbr", "seed": int,
     "generations": int, "train_agent_steps": int, "train_track_seeds": [int, ...],
     "train_best": [float, ...],   # the best (capped) distance of each generation
     "test": {"circuit": {"seeds": [...], "lap_fraction": [...], "clean_lap": [...],
                          "track_length": [...], "max_steps": [...]},
              "random-heldout": {...}},
     "wall_time": float}

``python -m baselines.studies.generalisation --seeds 5 --generations 40 --n-test 20 --out
results/published/generalisation-v0``
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

STUDY = "generalisation-v0"
CONDITIONS = ("circuit", "random")  # training conditions
REFERENCE = "bbr"
TRAIN_SPLIT = range(0, 50)  # reset seeds (= track identities) of the random training tracks
HELDOUT_START = 10_000  # held-out random tracks: range(HELDOUT_START, HELDOUT_START + n_test)
TEST_SETS = ("circuit", "random-heldout")
TRAIN_MAX_STEPS = 1200

ENV_KWARGS = dict(
    sensors="lasers7",
    action_type="discrete",
    gearbox="automatic",
    car_collisions=False,
    crash="destroy",
    max_laps=1,
)

__all__ = [
    "CONDITIONS",
    "HELDOUT_START",
    "STUDY",
    "TEST_SETS",
    "TRAIN_SPLIT",
    "run_one",
    "run_reference",
    "run_study",
    "test_seeds",
    "main",
]


class _Recorded:
    """A race env seen through the interface ``NeuroEvolutionMethod.race`` uses, which keeps
    every car's latest info and counts agent steps (one per live car per step)."""

    def __init__(self, env):
        self.env = env
        self.unwrapped = env.unwrapped
        self.possible_agents = env.possible_agents
        self.agent_steps = 0
        self.final: dict = {}

    @property
    def agents(self):
        return self.env.agents

    def observation_space(self, agent):
        return self.env.observation_space(agent)

    def reset(self, seed=None, options=None):
        observations, infos = self.env.reset(seed=seed, options=options)
        self.final = dict(infos)
        return observations, infos

    def step(self, actions):
        self.agent_steps += len(actions)
        result = self.env.step(actions)
        self.final.update(result[4])
        return result


def _make_env(**kwargs):
    from robo_arena import race_v0

    return race_v0.parallel_env(**{**ENV_KWARGS, **kwargs})


def _check_int(name: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}={value!r}: must be an integer >= {low}")
    if value < low:
        raise ValueError(f"{name}={value!r}: must be an integer >= {low}")
    return int(value)


def _check_seeds(seeds) -> list[int]:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        return list(range(_check_int("seeds", seeds, 1)))
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Iterable):
        raise ValueError(f"seeds={seeds!r}: must be a count >= 1 or a sequence of integer seeds >= 0")
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds=[]: give at least one seed (a count >= 1 or a sequence of integer seeds >= 0)")
    for seed in seeds:
        _check_int("seeds", seed, 0)
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds={seeds!r}: seeds must not repeat")
    return [int(seed) for seed in seeds]


def _check_conditions(conditions) -> tuple[str, ...]:
    if isinstance(conditions, str):
        conditions = (conditions,)
    conditions = tuple(conditions)
    if not conditions:
        raise ValueError(f"conditions=(): give at least one of {CONDITIONS}")
    for condition in conditions:
        if condition not in CONDITIONS:
            raise ValueError(f"conditions: {condition!r} is not a training condition; allowed: {CONDITIONS}")
    if len(set(conditions)) != len(conditions):
        raise ValueError(f"conditions={conditions!r}: conditions must not repeat")
    return conditions


def test_seeds(test_set: str, n_test: int) -> list[int]:
    """The reset seeds of a test set: ``circuit`` 0 .. n_test-1, ``random-heldout`` from 10 000."""
    n_test = _check_int("n_test", n_test, 1)
    if test_set == "circuit":
        return list(range(n_test))
    if test_set == "random-heldout":
        return list(range(HELDOUT_START, HELDOUT_START + n_test))
    raise ValueError(f"test_set={test_set!r}; allowed: {TEST_SETS}")


test_seeds.__test__ = False  # not a pytest test when imported into a test module


def _test_tracks(n_test: int) -> dict[str, list]:
    """Each test set as (seed, Track, max_steps) triples; a random track is the one
    ``reset(seed)`` builds for ``track="random"``."""
    from robo_arena.envs.race.tracks import circuit

    circuit_length = circuit().length
    probe = _make_env(n_cars=1, track="random", max_steps=1)
    tracks = {}
    for test_set in TEST_SETS:
        rows = []
        for seed in test_seeds(test_set, n_test):
            if test_set == "circuit":
                track = circuit()
            else:
                probe.reset(seed=seed)
                track = probe.unwrapped.sim.track
            limit = math.ceil(TRAIN_MAX_STEPS * max(1.0, track.length / circuit_length))
            rows.append((seed, track, limit))
        tracks[test_set] = rows
    return tracks


def _score(info: dict, track_length: float) -> tuple[float, bool]:
    lap_fraction = min(float(info["distance"]) / track_length, 1.0)
    clean = bool(info["lap"] >= 1 and not info["crashed"])
    return lap_fraction, clean


def _evaluate(drive, n_test: int) -> dict:
    """``drive(env, seed) -> final info of car_0`` on every test track."""
    test = {}
    for test_set, rows in _test_tracks(n_test).items():
        entry = {"seeds": [], "lap_fraction": [], "clean_lap": [], "track_length": [], "max_steps": []}
        for seed, track, limit in rows:
            env = _make_env(n_cars=1, track=track, max_steps=limit)
            lap_fraction, clean = _score(drive(env, seed), track.length)
            entry["seeds"].append(seed)
            entry["lap_fraction"].append(lap_fraction)
            entry["clean_lap"].append(clean)
            entry["track_length"].append(float(track.length))
            entry["max_steps"].append(limit)
        test[test_set] = entry
    return test


def run_one(train: str, seed: int, generations: int, n_test: int) -> dict:
    """Evolve seed 003's GA under one training condition with one seed, then test it."""
    from baselines.controllers import FeedForward
    from baselines.harness_methods import ga_seed003

    train = _check_conditions((train,))[0]
    seed = _check_int("seed", seed, 0)
    generations = _check_int("generations", generations, 1)
    n_test = _check_int("n_test", n_test, 1)
    started = time.perf_counter()
    method = ga_seed003()
    setup = method.setup
    network = FeedForward(8, setup.hidden, setup.n_outputs)
    rng = np.random.default_rng(seed)
    algorithm = method.make_algorithm(network.n_params, rng)
    env = _Recorded(_make_env(n_cars=setup.cars_per_race, track=train, max_steps=TRAIN_MAX_STEPS))
    track_seeds, best = [], []
    for _ in range(generations):
        genomes = algorithm.ask()
        if train == "circuit":
            race_seed = int(rng.integers(2**31))
        else:
            race_seed = int(rng.integers(TRAIN_SPLIT.start, TRAIN_SPLIT.stop))
        track_seeds.append(race_seed)
        distance = np.zeros(len(genomes))
        for start in range(0, len(genomes), setup.cars_per_race):
            group = genomes[start : start + setup.cars_per_race]
            d, _ = method.race(env, network, group, race_seed)
            lap_length = env.unwrapped.race_length
            distance[start : start + len(group)] = np.minimum(d, lap_length)
        algorithm.tell(distance)
        best.append(float(distance.max()))
    genome = algorithm.best_genome.copy()

    def drive(test_env, test_seed):
        recorded = _Recorded(test_env)
        method.race(recorded, network, genome[None], test_seed)
        return recorded.final["car_0"]

    return {
        "study": STUDY,
        "train": train,
        "seed": seed,
        "generations": generations,
        "train_agent_steps": int(env.agent_steps),
        "train_track_seeds": track_seeds,
        "train_best": best,
        "test": _evaluate(drive, n_test),
        "wall_time": time.perf_counter() - started,
    }


def run_reference(n_test: int, seed: int = 0) -> dict:
    """The BBR driver on the test tracks (no training), driven like ``BBRMethod`` drives it,
    with the harness's stall rule."""
    from baselines.bbr.race import RaceBBR
    from baselines.harness_methods import STALL_DISTANCE, STALL_STEPS

    n_test = _check_int("n_test", n_test, 1)
    seed = _check_int("seed", seed, 0)
    started = time.perf_counter()

    def drive(env, test_seed):
        driver = RaceBBR.for_env(env)
        observations, infos = env.reset(seed=test_seed)
        last = dict(infos)
        steps, best_at_check, check = 0, 0.0, 0
        while env.agents:
            observations, _, _, _, infos = env.step(driver({a: observations[a] for a in env.agents}))
            last.update(infos)
            steps += 1
            if steps - check >= STALL_STEPS:
                if last["car_0"]["distance"] - best_at_check < STALL_DISTANCE:
                    break
                best_at_check, check = last["car_0"]["distance"], steps
        return last["car_0"]

    return {
        "study": STUDY,
        "train": REFERENCE,
        "seed": seed,
        "generations": 0,
        "train_agent_steps": 0,
        "train_track_seeds": [],
        "train_best": [],
        "test": _evaluate(drive, n_test),
        "wall_time": time.perf_counter() - started,
    }


def _run_cell(cell: tuple) -> dict:
    train, seed, generations, n_test = cell
    if train == REFERENCE:
        return run_reference(n_test, seed)
    return run_one(train, seed, generations, n_test)


def run_study(
    out: str | Path,
    seeds: int | Sequence[int],
    generations: int,
    n_test: int,
    conditions: Sequence[str] = CONDITIONS,
    progress: bool = True,
    reference: bool = True,
) -> list[dict]:
    """Run every (condition, seed) not yet in ``out/results.jsonl`` (plus the BBR reference,
    seed 0, when ``reference``), appending each record as it finishes; return the records of
    the requested cells. ``seeds`` is a count (seeds 0 .. seeds-1) or a sequence of seeds.

    Records already in the file must have the same ``generations`` and ``n_test``: mixing
    protocols in one file raises ``ValueError`` (use another ``out``)."""
    from robo_arena.bench.grid import RESULTS_FILE, append_result, load_results

    seeds = _check_seeds(seeds)
    generations = _check_int("generations", generations, 1)
    n_test = _check_int("n_test", n_test, 1)
    conditions = _check_conditions(conditions)
    if not isinstance(reference, bool):
        raise ValueError(f"reference={reference!r}: must be True or False")
    cells = [(train, seed, generations, n_test) for train in conditions for seed in seeds]
    if reference:
        cells.append((REFERENCE, 0, 0, n_test))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RESULTS_FILE
    existing = {(r.get("train"), r.get("seed")): r for r in load_results(out) if r.get("study") == STUDY}
    for train, seed, gens, _ in cells:
        record = existing.get((train, seed))
        if record is None:
            continue
        have_test = len(record["test"]["circuit"]["seeds"])
        if record["generations"] != gens or have_test != n_test:
            raise ValueError(
                f"out={str(out)!r} already holds ({train!r}, seed {seed}) with generations="
                f"{record['generations']}, n_test={have_test}; this study asks generations={gens}, "
                f"n_test={n_test}: use another out directory"
            )
    todo = [cell for cell in cells if (cell[0], cell[1]) not in existing]
    bar = None
    if progress and todo:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), desc=STUDY, unit="run")
    try:
        for cell in todo:
            record = _run_cell(cell)
            append_result(path, record)
            if bar is not None:
                held_out = np.mean(record["test"]["random-heldout"]["lap_fraction"])
                bar.set_postfix_str(f"{record['train']} seed {record['seed']}: held-out lap {held_out:.2f}")
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    wanted = {(cell[0], cell[1]) for cell in cells}
    return [r for r in load_results(out) if r.get("study") == STUDY and (r["train"], r["seed"]) in wanted]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m baselines.studies.generalisation",
        description="generalisation-v0: seed 003's GA trained on the circuit or on random tracks, "
        "tested on the circuit and on held-out random tracks (with the BBR driver as reference).",
    )
    parser.add_argument("--seeds", type=int, default=5, help="seeds per condition: 0 .. SEEDS-1 (default 5)")
    parser.add_argument("--generations", type=int, default=40, help="GA generations per run (default 40)")
    parser.add_argument("--n-test", type=int, default=20, help="test tracks per test set (default 20)")
    parser.add_argument(
        "--conditions", nargs="+", default=list(CONDITIONS), metavar="CONDITION",
        help=f"training conditions, of {', '.join(CONDITIONS)} (default: both)",
    )
    parser.add_argument("--no-reference", action="store_true", help="skip the BBR reference record")
    parser.add_argument("--out", default="results/published/generalisation-v0", help="results directory")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        records = run_study(
            args.out, args.seeds, args.generations, args.n_test, conditions=args.conditions,
            progress=not args.no_progress, reference=not args.no_reference,
        )
    except ValueError as error:
        parser.error(str(error))
    for record in records:
        summary = ", ".join(
            f"{name}: lap {np.mean(entry['lap_fraction']):.2f}, clean {np.mean(entry['clean_lap']):.0%}"
            for name, entry in record["test"].items()
        )
        print(f"{record['train']:>7} seed {record['seed']}: {summary}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
