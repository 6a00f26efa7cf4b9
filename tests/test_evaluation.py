"""Population evaluation: race groups, executors, checkpointed runs (baselines.evaluation)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from baselines.evaluation import RaceEvaluator, make_executor, run_evolution
from baselines.evaluation.runner import CHECKPOINT_NAME, evaluate_population
from baselines.evolution import GA, RankGA, RankGAConfig
from robo_arena import race_v0

ROOT = Path(__file__).resolve().parents[1]
FIELDS = ("fitness", "criteria", "laps", "clean_laps", "crashed")


def tiny(**kw) -> RaceEvaluator:
    base = dict(k=4, max_steps=60, max_laps=1, stall_steps=20)
    base.update(kw)
    return RaceEvaluator(**base)


def assert_same(a, b):
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.env_steps, a.agent_steps) == (b.env_steps, b.agent_steps)


def genomes(ev, n, seed=0, std=1.0):
    return np.random.default_rng(seed).normal(0.0, std, (n, ev.n_params))


ZERO = dict(k=1, actions="continuous", max_steps=80, stall_steps=0)
ZERO_SCRIPT = (
    "import numpy as np; from baselines.evaluation import RaceEvaluator as R; "
    f"e = R(**{ZERO!r}); r = e.evaluate(np.zeros((1, e.n_params)), 3); "
    "print(repr(float(r.fitness[0])), repr(float(r.criteria[0, 1])), r.agent_steps)"
)


def test_zero_genome_known_fitness_everywhere():
    """All-zero FeedForward -> steer 0, accelerator 0.5, brake 0.5, as race_v0 drives it."""
    ev = RaceEvaluator(**ZERO)
    r1 = ev.evaluate(np.zeros((1, ev.n_params)), 3)
    r2 = ev.evaluate(np.zeros((1, ev.n_params)), 3)
    assert_same(r1, r2)
    env = race_v0.parallel_env(n_cars=1, max_steps=80, max_laps=1)
    env.reset(seed=3)
    for _ in range(80):
        if not env.agents:
            break
        *_, infos = env.step({"car_0": np.array([0.0, 0.5, 0.5], np.float32)})
    assert r1.fitness[0] == min(infos["car_0"]["race_distance"], env.sim.track.length)
    assert r1.criteria[0, 1] == -4.0  # did not finish: the race's full 80 steps at 20 Hz
    fresh = subprocess.run([sys.executable, "-c", ZERO_SCRIPT], cwd=ROOT, capture_output=True, text=True, check=True)
    assert fresh.stdout.split() == [repr(float(r1.fitness[0])), repr(float(r1.criteria[0, 1])), str(r1.agent_steps)]


def test_grid_slot_does_not_buy_fitness():
    """Copies of one full-throttle, straight-ahead genome crash into the hairpin's wall. The
    three in the left column of grid rows 0-2 (8 m apart; row 3 starts in the last bend) reach
    the same spot: their fitness, the race distance, agrees to within one control step's
    travel, although the distances they covered differ by the 16 m between the rows."""
    from robo_arena.envs.race.simulation import GRID_FRONT_GAP, GRID_ROW_SPACING

    ev = RaceEvaluator(k=8, sensors="lasers7", actions="continuous", hidden=(), car_collisions=False,
                       max_steps=400, stall_steps=0)
    w = np.zeros((9, 3))  # perceptron: 8 inputs + bias row -> steer, accelerator, brake
    w[8] = [0.0, 10.0, -10.0]  # steer 2 sigmoid(0) - 1 = 0, accelerator ~1, brake ~0
    genomes = np.tile(w.ravel(), (8, 1))
    assert genomes.shape[1] == ev.n_params
    result = ev.evaluate(genomes, 5)
    left = result.fitness[[0, 2, 4]]
    assert result.crashed[[0, 2, 4]].all() and left.min() > 80.0  # into the hairpin
    assert np.ptp(left) < 2.0, left
    env = race_v0.parallel_env(n_cars=8, sensors="lasers7", car_collisions=False, max_steps=400)
    env.reset(seed=5)
    final = {}
    while env.agents:
        *_, infos = env.step({a: np.array([0.0, 1.0, 0.0], np.float32) for a in env.agents})
        final.update(infos)
    covered = np.array([final[f"car_{i}"]["distance"] for i in (0, 2, 4)])
    raced = np.array([final[f"car_{i}"]["race_distance"] for i in (0, 2, 4)])
    assert covered[2] - covered[0] > 2 * GRID_ROW_SPACING - 2.0  # what a covered-distance fitness rewards
    np.testing.assert_allclose(covered - raced, GRID_FRONT_GAP + GRID_ROW_SPACING * np.arange(3))
    np.testing.assert_allclose(raced, left, atol=0.05)  # accelerator 1 here, sigmoid(10) there


def test_groups_of_k_in_order():
    ev = tiny(k=4)
    assert ev.groups(6) == [(0, 4), (4, 6)]
    g = genomes(ev, 6)
    whole = ev.evaluate(g, 11)
    first, second = ev.race_group(g[:4], 11, 0), ev.race_group(g[4:], 11, 1)
    np.testing.assert_array_equal(whole.fitness, np.concatenate([first.distance, second.distance]))
    assert whole.env_steps == first.env_steps + second.env_steps
    # the slice evaluated on its own, numbered as in the whole call, gives the same numbers
    np.testing.assert_array_equal(ev.evaluate(g[4:], 11, first_group=1).fitness, whole.fitness[4:])


@pytest.mark.parametrize("sensors, actions", [("torcs", "torcs"), ("lasers7", "discrete"), ("torcs", "continuous")])
def test_batched_equals_single_race_loop(sensors, actions):
    ev = tiny(k=2, sensors=sensors, actions=actions)
    g = genomes(ev, 7, seed=1)
    assert_same(ev.evaluate(g, 5, batched=True), ev.evaluate(g, 5, batched=False))


def driving_genomes(ev: RaceEvaluator, n: int, seed: int) -> np.ndarray:
    """Seed 000's 60-10-5 network set by hand to follow the track axis in 1st gear (hidden
    neuron 0: 4 x angle - 2 x track position -> steering), plus noise: cars that drive."""
    g = np.zeros(ev.n_params)
    g[0], g[10] = 4.0, -2.0  # inputs 0 (angle) and 1 (track position) -> hidden 0
    out = 61 * 10  # the (11, 5) output block
    g[out + 3], g[out + 50 + 3] = 8.0, -4.0  # hidden 0 -> steer, steer bias
    g[out + 50 + 0], g[out + 50 + 1], g[out + 50 + 4] = -0.85, -6.0, -0.92  # accelerator, brake, gear 1
    return g + np.random.default_rng(seed).normal(0.0, 0.05, (n, ev.n_params))


@pytest.mark.parametrize("sensors, actions, collisions", [("torcs", "torcs", True), ("lasers7", "discrete", False)])
def test_shared_space_equals_race_by_race(sensors, actions, collisions):
    """The races of a call in one RaceSimulation(n_races) give the same results as raced one
    after the other: 7 genomes in races of 2 (the last of 1), colliding cars, crashes and the
    stall rule ending races at different steps."""
    ev = tiny(k=2, sensors=sensors, actions=actions, car_collisions=collisions, max_steps=300)
    g = driving_genomes(ev, 7, seed=1) if actions == "torcs" else genomes(ev, 7, seed=1, std=0.5)
    shared = RaceEvaluator.from_dict({**ev.to_dict(), "shared_space": True})
    assert shared.shared_space
    single, together = ev.evaluate(g, 5, batched=False), shared.evaluate(g, 5)
    assert_same(single, together)
    races = [ev.race_group(g[i:i + 2], 5, i // 2) for i in range(0, 7, 2)]
    assert len({race.env_steps for race in races}) > 1  # the races ended at different steps
    assert single.crashed.any() and single.fitness.max() > 20


def test_shared_space_stops_a_stalled_race_where_it_is():
    """A race that the stall rule ends while its cars still roll stops there, although its
    simulation goes on stepping the other races (races 0 and 2 are slow and stall at step 20
    with the cars moving; races 1 and 3 accelerate harder and drive on into the hairpin)."""
    ev = tiny(k=2, car_collisions=False, max_steps=300, stall_distance=2.0)
    g = driving_genomes(ev, 7, seed=1)
    g = g[0] + (g - g[0]) * 0.2  # less noise: every car follows the axis
    g[[2, 3, 6], 61 * 10 + 50] = 1.0  # the accelerator's bias: sigmoid(1) = 0.73 instead of 0.3
    single = ev.evaluate(g, 5, batched=False)
    assert [ev.race_group(g[i:i + 2], 5, i // 2).env_steps for i in (0, 4)] == [20, 20]
    assert single.fitness[[2, 3, 6]].min() > 90 and single.fitness[[0, 1, 4, 5]].max() < 0
    assert_same(single, RaceEvaluator.from_dict({**ev.to_dict(), "shared_space": True}).evaluate(g, 5))


def test_bad_input():
    with pytest.raises(ValueError, match="shared_space"):
        RaceEvaluator(shared_space="yes")
    with pytest.raises(ValueError, match="k=17 is not allowed; allowed: a whole number >= 1 and <= 16"):  # as n_cars
        RaceEvaluator(k=17)
    with pytest.raises(TypeError, match=r"k=2.0 \(float\) is not allowed"):
        RaceEvaluator(k=2.0)
    assert RaceEvaluator(k=3).races(3).n == 3  # any race_v0 car count, not only seed 000's five
    with pytest.raises(ValueError, match="actions"):
        RaceEvaluator(actions="joystick")
    ev = tiny()
    with pytest.raises(ValueError, match="genome length"):
        ev.evaluate(np.zeros((2, 5)), 0)
    with pytest.raises(ValueError, match="kind"):
        make_executor("ray")


def test_dask_missing_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"robo-arena\[distributed\]"):
        make_executor("dask")


def _run(executor, generations=2):
    ev = tiny(k=4)
    algo = RankGA(ev.n_params, np.random.default_rng(4), RankGAConfig(pop_size=8, n_generations=generations))
    return run_evolution(algo, ev, generations, seed=4, executor=executor, progress=False)


def test_serial_process_dask_identical():
    ev = tiny(k=2)
    g = genomes(ev, 10, seed=2)
    serial = evaluate_population(ev, g, 9, make_executor("serial"))
    assert_same(serial, ev.evaluate(g, 9))
    reference = _run(make_executor("serial"))
    with make_executor("process", n_workers=2) as pool:
        assert_same(evaluate_population(ev, g, 9, pool), serial)
        in_pool = _run(pool)
    pytest.importorskip("distributed")
    with make_executor("dask", n_workers=2) as dask:
        assert_same(evaluate_population(ev, g, 9, dask), serial)
        on_dask = _run(dask)
    for other in (in_pool, on_dask):
        np.testing.assert_array_equal(other.best_genome, reference.best_genome)
        assert other.best_fitness == reference.best_fitness
        for name in ("best", "mean", "worst", "agent_steps"):
            np.testing.assert_array_equal(other.curve[name], reference.curve[name])


def _evolve_cmd(out: Path, generations: int) -> list[str]:
    return [sys.executable, "-m", "baselines.evaluation.evolve", "--algo", "ga-seed003", "--hidden", "8",
            "--pop", "8", "--k", "4", "--generations", str(generations), "--max-steps", "120",
            "--max-laps", "1", "--seed", "7", "--out", str(out), "--no-progress"]


def test_sigkill_then_resume_matches_uninterrupted(tmp_path):
    generations = 12
    full, killed = tmp_path / "full", tmp_path / "killed"
    subprocess.run(_evolve_cmd(full, generations), cwd=ROOT, check=True, capture_output=True)
    proc = subprocess.Popen(_evolve_cmd(killed, generations), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not (killed / "run.json").exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    generation_at_kill = json.loads((killed / "run.json").read_text())["generation"]
    assert 1 <= generation_at_kill < generations, "the run ended before it could be killed mid-way"
    assert not (killed / "summary.json").exists()
    subprocess.run(_evolve_cmd(killed, generations), cwd=ROOT, check=True, capture_output=True)
    a = json.loads((full / "summary.json").read_text())
    b = json.loads((killed / "summary.json").read_text())
    assert b["resumed_from"] is not None and b["resumed_from"] >= generation_at_kill
    assert (a["best_fitness"], a["best_criteria"], a["generations"]) == (b["best_fitness"], b["best_criteria"], b["generations"])
    np.testing.assert_array_equal(np.load(full / "best_genome.npy"), np.load(killed / "best_genome.npy"))
    curve_a = np.genfromtxt(full / "curve.csv", delimiter=",", names=True)
    curve_b = np.genfromtxt(killed / "curve.csv", delimiter=",", names=True)
    for name in ("best", "mean", "worst", "agent_steps"):
        np.testing.assert_array_equal(curve_a[name], curve_b[name])
    assert (full / "curve.png").stat().st_size > 0


def test_evolve_activation_flag_reaches_the_controller(tmp_path):
    """``evolve --activation tanh`` evolves tanh networks: recorded in the summary, and a
    different run (other fitnesses) from the sigmoid default with the same seed."""
    summaries = {}
    for activation in ("sigmoid", "tanh"):
        out = tmp_path / activation
        subprocess.run(_evolve_cmd(out, 2) + ["--activation", activation], cwd=ROOT, check=True, capture_output=True)
        summaries[activation] = json.loads((out / "summary.json").read_text())
    assert summaries["tanh"]["evaluator"]["activation"] == "tanh"
    assert summaries["sigmoid"]["evaluator"]["activation"] == "sigmoid"
    assert summaries["tanh"]["best_fitness"] != summaries["sigmoid"]["best_fitness"]


def test_corrupt_or_foreign_checkpoint_raises(tmp_path):
    ev = tiny()
    make = lambda: GA.preset("seed003", ev.n_params, np.random.default_rng(0), pop_size=4)  # noqa: E731
    run_evolution(make(), ev, 1, seed=0, checkpoint_dir=tmp_path, progress=False)
    assert (tmp_path / CHECKPOINT_NAME).exists()
    with pytest.raises(ValueError, match="another run"):
        run_evolution(make(), ev, 2, seed=1, checkpoint_dir=tmp_path, progress=False)
    with pytest.raises(ValueError, match="another run"):
        run_evolution(make(), tiny(max_steps=61), 2, seed=0, checkpoint_dir=tmp_path, progress=False)
    with pytest.raises(ValueError, match="another run"):
        run_evolution(make(), tiny(inputs="centred"), 2, seed=0, checkpoint_dir=tmp_path, progress=False)
    (tmp_path / CHECKPOINT_NAME).write_bytes(b"not an npz at all")
    with pytest.raises(ValueError, match="corrupt"):
        run_evolution(make(), ev, 2, seed=0, checkpoint_dir=tmp_path, progress=False)


def test_evolve_help():
    out = subprocess.run([sys.executable, "-m", "baselines.evaluation.evolve", "--help"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    assert "--algo" in out and "--executor" in out and "curve.png" in out


class ScriptedEvaluator:
    """A stand-in evaluator: the n-th call returns ``laps[n]`` laps for its first genome."""

    n_params = 3

    def __init__(self, laps):
        self.laps, self.calls = list(laps), 0

    def groups(self, n):
        return [(0, n)]

    def to_dict(self):
        return {"laps": self.laps}

    def evaluate(self, genomes, seed, first_group=0):
        from baselines.evaluation.race import EvaluationResult

        n, laps = len(genomes), np.zeros(len(genomes), np.int64)
        laps[0] = self.laps[self.calls]
        self.calls += 1
        fitness = 100.0 + 441.0 * laps
        return EvaluationResult(fitness=fitness, criteria=np.stack([fitness, -np.ones(n)], 1), laps=laps,
                                clean_laps=laps.copy(), crashed=np.ones(n, bool), env_steps=1, agent_steps=n)


def test_curve_counts_laps_of_every_evaluation_of_a_generation():
    # RankGA evaluates twice a generation (after recombination, after mutation): a lap in
    # the first evaluation of generation 2 must show in that generation's row.
    ev = ScriptedEvaluator(laps=[0, 0, 0, 1, 0])
    algo = RankGA(3, np.random.default_rng(0), RankGAConfig(pop_size=4, n_generations=2))
    run = run_evolution(algo, ev, 2, seed=0, progress=False)
    assert run.curve["max_laps"].tolist() == [0, 1] and run.curve["max_clean_laps"].tolist() == [0, 1]
    assert run.curve["best_so_far"].tolist() == [100.0, 541.0]
    assert run.curve["best"].tolist() == [100.0, 100.0]  # the generation's last evaluation
    assert run.curve["crashed"].tolist() == [12, 8]  # init + 2 evaluations, then 2 evaluations


def test_centred_inputs_respond_to_what_the_car_sees():
    from baselines.controllers import FeedForward
    from baselines.race_inputs import race_inputs

    obs = np.zeros((2, 60))
    obs[:, 2:21] = [[4.0 / 200] * 19, [40.0 / 200] * 19]  # walls at 4 m, then 40 m
    obs[:, 21] = [0.0, 0.25]  # at rest, 25 m/s
    obs[:, 24:60] = [[1.0] * 36, [10.0 / 200] * 36]  # no car near, then cars 10 m away
    x = race_inputs(obs, "torcs", "centred")
    np.testing.assert_allclose(x[:, 2], [2 * 4 / 50 - 1, 2 * 40 / 50 - 1])
    np.testing.assert_allclose(x[:, 21], [-1.0, 0.0])
    np.testing.assert_allclose(x[:, 24], [0.0, 0.95])
    np.testing.assert_array_equal(race_inputs(obs, "torcs", "unit"), obs)
    lasers = race_inputs(np.array([[0.0] * 7 + [0.25]]), "lasers7", "centred")
    np.testing.assert_allclose(lasers, [[-1.0] * 7 + [0.0]])
    with pytest.raises(ValueError, match="inputs='raw'"):
        race_inputs(obs, "torcs", "raw")
    with pytest.raises(ValueError, match="lasers7 observations have 8"):
        race_inputs(obs, "lasers7", "centred")
    with pytest.raises(ValueError, match="inputs"):
        RaceEvaluator(inputs="scaled")
    # Along a lap driven by the BBR driver, a random seed-000 network's outputs follow what
    # the car sees with centred inputs; on race_v0's own normalisation they hardly move.
    from baselines.bbr.race import RaceBBR
    from robo_arena import race_v0

    sim = race_v0.batch_env(n_cars=1, action_type="continuous", gearbox="automatic", max_steps=400)
    sim.reset(np.random.default_rng(0))
    driver, seen = RaceBBR("torcs", "continuous"), []
    for _ in range(400):
        seen.append(sim.observe()[0].astype(np.float64))
        sim.step(np.c_[driver.act(sim.observe()), np.zeros(1)])
    assert sim.race_distance()[0] > 250  # past the hairpin and the next bends
    lap = np.array(seen)
    net = FeedForward(60, (10,), 3)
    params = net.from_genomes(np.random.default_rng(1).normal(0.0, 5.0, (200, net.n_params)))
    spread = {kind: net.act(params, np.broadcast_to(race_inputs(lap, "torcs", kind), (200,) + lap.shape).copy())[0]
              .std(axis=1).mean() for kind in ("unit", "centred")}
    assert spread["centred"] > 3 * spread["unit"]


def _hand_driver(lane: float, speed: float) -> np.ndarray:
    """A hand-set 60-10-3 genome for centred torcs inputs: steer 2 angle - 2 (track position -
    lane), throttle below ``speed`` m/s and brake above it (automatic gearbox)."""
    w1, w2 = np.zeros((61, 10)), np.zeros((11, 3))
    w1[0, 0], w1[1, 0], w1[60, 0] = 2.0, -2.0, 2.0 * lane  # hidden 0: the steering sum
    w1[21, 1], w1[60, 1] = 20.0, -20.0 * (speed / 25.0 - 1.0)  # hidden 1: "faster than speed"
    w2[0, 0], w2[10, 0] = 8.0, -4.0
    w2[1, 1], w2[10, 1] = -20.0, 10.0
    w2[1, 2], w2[10, 2] = 20.0, -15.0
    return np.concatenate([w1.ravel(), w2.ravel()])


def _parked() -> np.ndarray:
    w1, w2 = np.zeros((61, 10)), np.zeros((11, 3))
    w2[10, 1], w2[10, 2] = -20.0, 20.0  # no throttle, full brake
    return np.concatenate([w1.ravel(), w2.ravel()])


@pytest.mark.parametrize("shared", [False, True])
def test_a_clean_lap_counts_though_the_car_crashes_later(shared):
    """Car 0 laps cleanly at 12 m/s, then runs into car 2 (3 m/s, same lane) on its second lap:
    its result keeps the clean lap (the simulation's own streak drops to 0 at the contact)."""
    ev = RaceEvaluator(k=4, actions="continuous", inputs="centred", car_collisions=True, max_steps=2400,
                       max_laps=3, shared_space=shared)
    genomes_ = np.stack([_hand_driver(0.5, 12.0), _parked(), _hand_driver(0.5, 3.0), _parked()])
    result = ev.evaluate(genomes_, 0)
    assert result.laps.tolist() == [1, 0, 0, 0] and result.crashed.tolist() == [True, False, True, False]
    assert result.clean_laps.tolist() == [1, 0, 0, 0]
    assert 441.0 < result.fitness[0] < 2 * 441.0  # destroyed on its second lap
