"""The source papers' findings, re-measured on robo_arena from the committed results files.

Each :class:`~robo_arena.bench.findings.Finding` below names a claim of a seed paper, the
published folders it reads and a measure built from the helpers of
:mod:`robo_arena.bench.findings` (which also states the decision rules). :data:`PAPER_FINDINGS`
is what :func:`baselines.registration.register` registers for the results page
(``robo-arena report results/ --page`` rebuilds ``docs/results.md`` byte for byte); :data:`SCALE`
says how each published folder was made, and why at that scale.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import stats

from robo_arena.bench.findings import (
    HELD,
    INCONCLUSIVE,
    NOT_HELD,
    Data,
    Finding,
    FindingSet,
    Measurement,
    best_evaluation,
    compare_costs,
    compare_scores,
    directional_verdict,
    fmt_interval,
    fmt_mean_ci,
    fmt_number,
    fmt_p,
    fmt_rate,
    mean_difference,
    new_figure,
    not_run,
    p_value_verdict,
    save_figure,
    strip_plot,
)
from robo_arena.bench.stats import (
    compare_success,
    kaplan_meier,
    km_median,
)


def seed003_ga_vs_ppo(data: Data, figure: Path) -> Measurement:
    return compare_costs(data, "race-clean-laps-v0", "ga-seed003", "ppo", figure, "cars destroyed", spread=True)


def seed003_cars_per_generation(data: Data, figure: Path) -> Measurement:
    return compare_costs(data, "race-clean-laps-v0", "ga-seed003", "ga-seed003-c5", figure, "cars destroyed")


def seed003_ga_vs_ppo_v1(data: Data, figure: Path) -> Measurement:
    return compare_costs(data, "race-clean-laps-v1", "ga-seed003-paper", "ppo-kth", figure, "cars charged",
                         spread=True, worse_folder="race-clean-laps-v1-ppo-kth-20k")


def seed003_cars_per_generation_v1(data: Data, figure: Path) -> Measurement:
    return compare_costs(data, "race-clean-laps-v1", "ga-seed003-paper", "ga-seed003-paper-c5", figure,
                         "cars charged")


CARS_PER_RACE_METHODS = {1: "rankga-seed000-k1", 2: "rankga-seed000-k2", 4: "rankga-seed000-k4",
                         8: "rankga-seed000", 16: "rankga-seed000-k16"}


def seed000_cars_per_race(data: Data, figure: Path) -> Measurement:
    folder = "race-cars-per-race-v0"
    runs = {k: data.grid(folder, method) for k, method in CARS_PER_RACE_METHODS.items()}
    missing = [CARS_PER_RACE_METHODS[k] for k, r in runs.items() if not r]
    if missing:
        return not_run(f"no runs of {', '.join(missing)} in results/published/{folder}/")
    few = [float(r["solved"]) for k in (1, 2, 4) for r in runs[k]]
    many = [float(r["solved"]) for k in (8, 16) for r in runs[k]]
    left = {k: [r["race"]["best_distance_left_m"] for r in rs] for k, rs in runs.items()}
    finishers = {k: [r["race"]["finishers"] for r in rs] for k, rs in runs.items()}
    rho, p_value = stats.spearmanr([k for k, v in left.items() for _ in v], [x for v in left.values() for x in v])
    detail = [
        "| cars per race | runs | a car finished (runs, 95 % Wilson) | finishers (mean) | best car's distance left "
        "(m, median) | best time (s, median) | best car's damage (median) | agent-steps to the first finish "
        "(Kaplan-Meier median) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, rs in runs.items():
        times = [r["race"]["best_time_s"] for r in rs if r["race"]["best_time_s"] is not None]
        to_finish = km_median(kaplan_meier([r["agent_steps"] for r in rs], [r["solved"] for r in rs]))
        detail.append(
            f"| {k} | {len(rs)} | {fmt_rate(sum(r['solved'] for r in rs), len(rs))} | {np.mean(finishers[k]):.1f} | "
            f"{np.median(left[k]):,.0f} | {f'{np.median(times):.1f}' if times else '—'} | "
            f"{np.median([r['race']['best_damage'] for r in rs]):,.0f} | "
            f"{f'{to_finish:,.0f}' if to_finish is not None else 'not reached'} |"
        )
    detail.append(f"Budget {runs[1][0]['budget']:,} agent-steps per run (the task's default is 10,000,000). "
                  f"Spearman's rank correlation of cars per race with the best car's distance left: "
                  f"rho = {rho:.2f} (p = {p_value:.3f}).")
    if sum(few) + sum(many) == 0:
        verdict = INCONCLUSIVE
        ci = "—"
        detail.append("Why not decided: no run finished the lap within the budget, so finishing cannot "
                      "collapse; the distance-left column is the only one of Table 4's that varies.")
        ours = (f"no car finished at any k within the budget; median distance left "
                f"{', '.join(f'k={k}: {np.median(v):,.0f} m' for k, v in left.items())}")
    else:
        more, less = compare_success(int(sum(few)), len(few), int(sum(many)), len(many))
        verdict = p_value_verdict(more, less)
        ci = (f"finishing k ≤ 4 {fmt_rate(int(sum(few)), len(few))}, k ≥ 8 {fmt_rate(int(sum(many)), len(many))}; "
              f"Fisher, one-sided: k ≤ 4 more often p {fmt_p(more)}")
        ours = f"a car finished in {int(sum(few))}/{len(few)} runs with k ≤ 4 and {int(sum(many))}/{len(many)} with k ≥ 8"
    fig = new_figure(9.0, 3.6)
    left_axes, right_axes = fig.subplots(1, 2)
    ks = list(runs)
    left_axes.boxplot([[r["agent_steps"] for r in runs[k]] for k in ks], tick_labels=[str(k) for k in ks])
    left_axes.set_xlabel("cars per race (k)")
    left_axes.set_ylabel("agent-steps to the first finish\n(the budget when none)")
    right_axes.bar([str(k) for k in ks], [np.mean([r["solved"] for r in runs[k]]) for k in ks], color="C1")
    right_axes.set_xlabel("cars per race (k)")
    right_axes.set_ylabel("share of runs in which a car finished")
    right_axes.set_ylim(0, 1)
    save_figure(fig, figure)
    return Measurement(ours, " + ".join(str(len(r)) for r in runs.values()), ci, verdict, tuple(detail), figure)


def _capture_comparison(data: Data, figure: Path, better: tuple, worse: tuple, names: tuple,
                        title: str) -> Measurement:
    """Claim: the BBR predator catches more in condition ``better`` (arena, predator_light)
    than in ``worse``."""
    records = sorted(data.records("predator-prey-arena-v0"), key=lambda r: r["seed"])

    def rates(arena: str, light: bool) -> list[float]:
        return [r["capture_rate"] for r in records if r["arena"] == arena and r["predator_light"] == light]

    a, b = rates(*better), rates(*worse)
    if not a or not b:
        return not_run("no records in results/published/predator-prey-arena-v0/")
    diff, low, high = mean_difference(a, b)
    verdict = directional_verdict(low, high)
    epochs = records[0]["epochs"]
    ours = f"BBR predator's capture rate vs the BBR prey: {names[0]} {fmt_mean_ci(a)}, {names[1]} {fmt_mean_ci(b)}"
    detail = [f"{len(a)} runs of {epochs} epochs per condition (switched starts; the same starts in every condition); "
              "intervals: 95 % t (Welch's for the difference)."]
    strip_plot({names[0]: a, names[1]: b}, "capture rate", title, figure)
    return Measurement(ours, f"{len(a)} + {len(b)} runs of {epochs} epochs",
                       f"{names[0]} − {names[1]}: {fmt_number(diff)} {fmt_interval(low, high)}", verdict, tuple(detail), figure)


def seed004_obstacles_favour_prey(data: Data, figure: Path) -> Measurement:
    # claim: capture rate lower in the obstacle arena, i.e. empty - obstacles > 0
    return _capture_comparison(data, figure, ("empty", False), ("obstacles", False), ("empty", "obstacles"),
                               "fixed behaviours: empty vs obstacle arena")


def seed004_light_helps_predator_bbr(data: Data, figure: Path) -> Measurement:
    return _capture_comparison(data, figure, ("obstacles", True), ("obstacles", False),
                               ("with light sensors", "without"), "BBR predator in the obstacle arena")


def seed004_light_helps_predator_ga(data: Data, figure: Path) -> Measurement:
    return compare_scores(data, "hunt-v0", "ga-seed004-light", "ga-seed004", figure,
                          "best evaluation capture rate")


def seed004_modular_worse(data: Data, figure: Path) -> Measurement:
    return compare_scores(data, "hunt-v0", "ga-seed004-light", "ga-seed004-modular", figure,
                          "best evaluation capture rate")


def _master_regressions(master: list[float]) -> float:
    """How much a champion's master fitness falls below its predecessor's, per generation."""
    m = np.asarray(master, float)
    return float(np.mean(np.maximum(0.0, m[:-1] - m[1:]))) if len(m) > 1 else 0.0


def seed004_depth_steadier(data: Data, figure: Path) -> Measurement:
    import json

    folder = data.root / "coevolution-seed004"
    summaries = sorted(folder.glob("seed*/summary.json")) if folder.is_dir() else []
    if not summaries:
        return not_run("no co-evolution summaries in results/published/coevolution-seed004/")
    summaries = [json.loads(path.read_text()) for path in summaries]
    by_depth: dict[int, list[dict]] = {}
    for summary in summaries:
        for result in summary["results"]:
            by_depth.setdefault(result["depth"], []).append(result)
    if not {1, 10} <= set(by_depth):
        return not_run("the co-evolution summaries lack depth 1 or depth 10")
    falls = {d: [_master_regressions(r["master_predator"]) + _master_regressions(r["master_prey"]) for r in rs]
             for d, rs in by_depth.items()}
    diff, low, high = mean_difference(falls[1], falls[10])
    verdict = directional_verdict(low, high)
    detail = ["Steadiness = the mean fall of a champion's master fitness below its predecessor's, per "
              "generation, predator plus prey (0: master fitness never falls)."]
    flat = all(len(set(r["master_predator"])) == 1 and len(set(r["master_prey"])) == 1
               for rs in by_depth.values() for r in rs)
    if flat:
        verdict = INCONCLUSIVE
        detail.append("Why not decided: every master-fitness curve is flat (no champion ever caught an opposing "
                      "champion in the CIAO games), so there is nothing to be steady or unsteady about; the "
                      "reduced run only shows seed 004's initial bootstrapping phase.")
    settings = summaries[0]["settings"]
    detail.append(f"Per run: population {settings['pop']}, {settings['generations']} generations, "
                  f"{settings['epochs']} epochs a pairing (seed 004: 100, 500, 4).")
    fig = new_figure(9.0, 3.4)
    for axes, depth in zip(fig.subplots(1, 2), (1, 10)):
        for i, result in enumerate(by_depth[depth]):
            axes.plot(result["master_predator"], color="C0", alpha=0.7, label="predator" if i == 0 else None)
            axes.plot(result["master_prey"], color="C1", alpha=0.7, label="prey" if i == 0 else None)
        axes.set_title(f"hall-of-fame depth {depth}", fontsize="medium")
        axes.set_xlabel("generation")
        axes.set_ylabel("master fitness")
        axes.set_ylim(-0.05, 1.05)
        axes.legend(fontsize="small")
    save_figure(fig, figure)
    ours = (f"mean fall of master fitness per generation: depth 1 {fmt_mean_ci(falls[1], 3)}, "
            f"depth 10 {fmt_mean_ci(falls[10], 3)}")
    return Measurement(ours, f"{len(falls[1])} + {len(falls[10])}",
                       f"depth 1 − depth 10: {fmt_number(diff, 3)} {fmt_interval(low, high, 3)}", verdict, tuple(detail), figure)


def seed002_bbr_vs_ga(data: Data, figure: Path) -> Measurement:
    folder = "rover-route-v0"
    bbr, ga = data.grid(folder, "bbr"), data.grid(folder, "ga-seed002")
    if not bbr or not ga:
        return not_run(f"no runs of {'bbr' if not bbr else 'ga-seed002'} in results/published/{folder}/")
    a, b = [float(r["solved"]) for r in bbr], [float(r["solved"]) for r in ga]
    more, less = compare_success(int(sum(a)), len(a), int(sum(b)), len(b))
    verdict = p_value_verdict(more, less)
    if verdict == HELD and min(a) < 1:
        verdict = INCONCLUSIVE  # the claim is that the BBR always completes both routes
    best = [best_evaluation(r) for r in ga]
    ours = (f"runs whose controller took the beacon's route in 10 of 10 evaluation episodes (5 lit, 5 unlit): "
            f"bbr {int(sum(a))}/{len(a)}, ga-seed002 {int(sum(b))}/{len(b)} (its best evaluation score "
            f"{fmt_mean_ci(best)})")
    detail = [f"Budget {ga[0]['budget']:,} agent-steps per run (the task's default: 15,000,000, seed 002's "
              "80 genomes x 100 generations)."]
    strip_plot({"bbr": [best_evaluation(r) for r in bbr], "ga-seed002": best}, "best evaluation score", folder,
                figure, hline=1.0)
    return Measurement(ours, f"{len(a)} + {len(b)}",
                       f"bbr {fmt_rate(int(sum(a)), len(a))}, ga {fmt_rate(int(sum(b)), len(b))}; Fisher, one-sided: "
                       f"bbr more often p {fmt_p(more)}", verdict, tuple(detail), figure)


def seed001_mutation(data: Data, figure: Path) -> Measurement:
    return compare_scores(data, "phototaxis-v0", "ga-seed001-trnn", "ga-seed001-trnn-total", figure,
                          "best evaluation reach rate", equivalent=True)


def seed001_presel(data: Data, figure: Path) -> Measurement:
    return compare_scores(data, "phototaxis-v0", "ga-seed001-trnn", "ga-seed001-trnn-random", figure,
                          "best evaluation reach rate")


def seed001_trnn_vs_pnn_paper(data: Data, figure: Path) -> Measurement:
    return compare_costs(data, "phototaxis-v0-paper", "ga-seed001-trnn-paper", "ga-seed001-pnn-paper", figure,
                         "training episodes")


def generalisation(data: Data, figure: Path) -> Measurement:
    records = data.records("generalisation-v0")
    trained = {train: sorted((r for r in records if r["train"] == train), key=lambda r: r["seed"])
               for train in ("circuit", "random")}
    if not trained["circuit"] or not trained["random"]:
        return not_run("no records in results/published/generalisation-v0/")

    def score(record, test):
        return float(np.mean(record["test"][test]["lap_fraction"]))

    own = [score(r, "circuit") for r in trained["circuit"]]
    unseen = [score(r, "random-heldout") for r in trained["circuit"]]
    split = [score(r, "random-heldout") for r in trained["random"]]
    diff, low, high = mean_difference(own, unseen, paired=True)
    gain, gain_low, gain_high = mean_difference(split, unseen)
    # held: circuit-trained drivers lose on unseen tracks AND drivers trained on many tracks do
    # better there; a driver that has not learned its own track cannot show either
    drop, helps = directional_verdict(low, high), directional_verdict(gain_low, gain_high)
    verdict = HELD if drop == helps == HELD else NOT_HELD if NOT_HELD in (drop, helps) else INCONCLUSIVE
    bbr = [r for r in records if r["train"] == "bbr"]
    detail = [
        f"Drivers evolved with seed 003's GA ({trained['circuit'][0]['generations']} generations of 10 cars) on "
        "`circuit`, or on random tracks of a training split (reset seeds 0-49); each best driver then "
        f"drives alone on {len(trained['circuit'][0]['test']['random-heldout']['lap_fraction'])} held-out random "
        "tracks (reset seeds from 10,000). Score: the share of one lap driven before a crash or a stall.",
        f"Drivers trained on random tracks, on held-out random tracks: {fmt_mean_ci(split)}; minus the "
        f"circuit-trained drivers there: {fmt_number(gain)} {fmt_interval(gain_low, gain_high)}. The verdict needs both: "
        "circuit-trained drivers lose on unseen tracks, and training on many tracks helps there.",
    ]
    if float(np.mean(own)) < 0.5:
        verdict = INCONCLUSIVE
        detail.append(f"Why not decided: the circuit-trained drivers cover only {np.mean(own):.2f} of a lap of "
                      "their own track at this budget, so a drop on unseen tracks cannot be told from not "
                      "having learned to drive.")
    if bbr:
        detail.append(f"The BBR driver (no training): circuit {score(bbr[0], 'circuit'):.2f}, held-out random tracks "
                      f"{score(bbr[0], 'random-heldout'):.2f}.")
    strip_plot({"circuit-trained\non circuit": own, "circuit-trained\non held-out": unseen,
                 "random-trained\non held-out": split}, "share of a lap driven", "generalisation", figure)
    ours = (f"circuit-trained drivers: {fmt_mean_ci(own)} of a lap on `circuit`, {fmt_mean_ci(unseen)} on held-out "
            f"random tracks")
    return Measurement(ours, f"{len(own)} drivers (paired)",
                       f"circuit − held-out: {fmt_number(diff)} {fmt_interval(low, high)}", verdict, tuple(detail), figure)


# How each published folder was made, and why at that scale (a 2-core laptop, one session).
SCALE: dict[str, tuple[str, str]] = {
    "phototaxis-v0": (
        "robo-arena bench --tasks phototaxis-v0 --methods bbr ga-seed001-trnn ga-seed001-pnn ppo --seeds 10 "
        "--budget 300000 --executor process --workers 2 --out results/published/phototaxis-v0; the same with "
        "--methods ga-seed001-trnn-random ga-seed001-trnn-total --seeds 5, and with --methods cmaes openai-es "
        "--seeds 3 (serial, added later)",
        "10 seeds as seed 001 ran (5 for the two extra TRNN cells); 300,000 agent-steps, a quarter of the "
        "task's default (about 50 of seed 001's 200 generations), 2-4 minutes a GA run; the ES cells (issue 24) "
        "at the GAs' budget, 3 seeds each (no finding rests on them), 4-40 minutes a run beside other jobs",
    ),
    "phototaxis-v0-paper": (
        "robo-arena bench --tasks phototaxis-v0 --methods ga-seed001-trnn-paper ga-seed001-pnn-paper --seeds 5 "
        "--budget 1200000 --out results/published/phototaxis-v0-paper",
        "seed 001's own budget (30 genotypes x 200 generations; the presets return after generation 200: "
        "6,000 episodes of at most 200 steps fit the 1,200,000 agent-steps, and a run whose every episode lasts "
        "200 steps ends on both at its last step), 5 seeds each as issue 24 asks (seed 001 ran 10): up to 4 "
        "minutes of CPU a TRNN run, 10-12 a PNN run, beside one other job",
    ),
    "rover-route-v0": (
        "robo-arena bench --tasks rover-route-v0 --methods bbr ga-seed002 --seeds 10 --budget 300000 "
        "--executor process --workers 2 --out results/published/rover-route-v0; cmaes openai-es with --seeds 3 "
        "(serial, added later)",
        "300,000 agent-steps (2 % of the default 15,000,000: about 2 of seed 002's 100 generations), "
        "3-4 minutes a GA run; the ES cells (issue 24) at the GA's budget, 3 seeds each (no finding rests on "
        "them), 2.5-4 minutes a run beside five other jobs",
    ),
    "hunt-v0": (
        "robo-arena bench --tasks hunt-v0 --methods ga-seed004 ga-seed004-light ga-seed004-modular --seeds 3 "
        "--budget 120000 --executor process --workers 2 --out results/published/hunt-v0; bbr "
        "coevolution-seed004 ppo likewise; cmaes openai-es with --seeds 3 (serial, added later)",
        "3 seeds of 120,000 agent-steps (300 training epochs, 3 % of the default 4,000,000; seed 004 ran 4 "
        "runs of 500 generations): every 20 training epochs the monitor plays 40 evaluation epochs, so a run "
        "plays three times its budget, 3-5 minutes; the ES cells (issue 24) at the GA's budget, 2-3 minutes a "
        "run beside other jobs",
    ),
    "evade-v0": (
        "robo-arena bench --tasks evade-v0 --methods bbr ga-seed004 ppo --seeds 3 --budget 120000 "
        "--executor process --workers 2 --out results/published/evade-v0; cmaes openai-es with --seeds 3 "
        "(serial, added later)",
        "as hunt-v0",
    ),
    "race-cars-per-race-v0": (
        "robo-arena bench --tasks race-cars-per-race-v0 --methods rankga-seed000-k1 rankga-seed000-k2 "
        "rankga-seed000-k4 rankga-seed000 rankga-seed000-k16 --seeds 5 --budget 1000000 --executor process "
        "--workers 2 --out results/published/race-cars-per-race-v0; bbr with --seeds 10; cmaes openai-es with --seeds 3 "
        "(serial, added later)",
        "5 seeds of 1,000,000 agent-steps per k (10 % of the default 10,000,000; seed 000 ran 10 per k; k = 2 "
        "to 16 run again after the race-distance fitness fix of the changelog, k = 1 is unaffected by it): 1-4 "
        "minutes a run; the ES cells (issue 24) at the same budget, 3 seeds each (no finding rests on them), 2-29 "
        "minutes a run beside other jobs",
    ),
    "race-clean-laps-v0": (
        "robo-arena bench --tasks race-clean-laps-v0 --target 1 --methods ga-seed003 ga-seed003-c5 --seeds 5 "
        "--budget 1000000 --executor process --workers 2 --out results/published/race-clean-laps-v0; ppo "
        "and bbr with --seeds 10; rankga-seed000 and rankga-seed000-centred with --seeds 5 (added later); cmaes "
        "openai-es with --seeds 3 (serial, added later)",
        "one clean lap instead of 100, and 1,000,000 agent-steps instead of 20,000,000 (a GA run at that "
        "budget takes 2-4 minutes, a PPO run 3); 5 seeds for each GA, 10 for PPO and the BBR; the ES cells "
        "(issue 24) at the GAs' budget, 3 seeds each (no finding rests on them), 1-6 minutes a run beside other jobs",
    ),
    "race-clean-laps-v0-ppo-batched": (
        "robo-arena bench --tasks race-clean-laps-v0 --methods ppo-batched --seeds 5 "
        "--out results/published/race-clean-laps-v0-ppo-batched; seeds 5-9 added with --seeds 10 "
        "--executor process --workers 2",
        "the task itself (100 clean laps, the default budget of 20,000,000 agent-steps) for the batched PPO "
        "layout: 4-13 minutes a solved seed, 19 minutes for the one that spent the budget; 10 seeds, as "
        "seed 003 ran its RL (no finding rests on it)",
    ),
    "race-clean-laps-v0-ga-seed003-budget": (
        "robo-arena bench --tasks race-clean-laps-v0 --target 1 --methods ga-seed003 --seeds 5 --executor process "
        "--workers 2 --out results/published/race-clean-laps-v0-ga-seed003-budget; seeds 5, "
        "6 and 8 added with --seeds 10, seeds 7 and 9 later with the same command",
        "one clean lap within the task's default budget of 20,000,000 agent-steps (Must show 3 of issue 6): "
        "3 to 57 minutes a run, two at a time; 10 seeds, as seed 003 ran (no finding rests on it)",
    ),
    "race-clean-laps-v0-target10": (
        "robo-arena bench --tasks race-clean-laps-v0 --target 10 --methods ppo --seeds 2 --budget 2000000 "
        "--out results/published/race-clean-laps-v0-target10",
        "a longer PPO run: 10 clean laps within 2,000,000 agent-steps, 2 seeds (no finding rests on it)",
    ),
    "predator-prey-arena-v0": (
        "python -m baselines.studies.predator_prey_arena --seeds 10 --epochs 20 "
        "--out results/published/predator-prey-arena-v0",
        "10 runs of 20 epochs per condition (a second each); fixed behaviours need no training",
    ),
    "coevolution-seed004": (
        "python benchmarks/coevolve_predator_prey.py --seed N --workers 2 "
        "--out results/published/coevolution-seed004/seedN",
        "the benchmark's reduced settings (population 10, 12 generations, 2 epochs a pairing; seed 004: 100, "
        "500, 4), 8 minutes a seed for both depths",
    ),
    "generalisation-v0": (
        "python -m baselines.studies.generalisation --seeds 5 --generations 100 --n-test 20 "
        "--out results/published/generalisation-v0",
        "5 seeds per condition of 100 generations of 10 cars (1,000 cars; seed 003's GA needed about 3,000 "
        "for 100 laps of its track), 1-5 minutes a run",
    ),
    "race-clean-laps-v1": (
        "robo-arena bench --tasks race-clean-laps-v1 --methods ga-seed003-paper --seeds 10 "
        "--executor process --workers 2 --out results/published/race-clean-laps-v1; ga-seed003-paper-c5 with "
        "--seeds 10, cmaes openai-es with --seeds 3 and bbr with --seeds 10 (serial, added later)",
        "the task itself (100 clean laps within its budget of 20,000 cars: 2,000 generations of 10, 4,000 of 5; "
        "the harness's limit of 40,000,000 agent-steps is never reached), 8-11 minutes a GA run beside other "
        "jobs (2-4 minutes for the later 5-car runs); 10 seeds as seed 003 ran each GA setting, 3 for "
        "each ES (issue 24); the BBR, one car, drives the 100 laps at cost 0 in about 40 s of CPU a run",
    ),
    "race-clean-laps-v1-ablations": (
        "robo-arena bench --tasks race-clean-laps-v1 --methods ga-seed003-paper+uniform11 ga-seed003-paper+bias "
        "ga-seed003-paper+elite ga-seed003-paper+distance ga-seed003-paper+fixed-p "
        "ga-seed003-paper+crossover-each ga-seed003-paper+literal-compare --seeds 10 "
        "--out results/published/race-clean-laps-v1-ablations",
        "ga-seed003-paper's one-deviation ablations on the task itself, 10 seeds each as the preset's own grid "
        "(3 each first, then 10), 1-6 minutes a run beside other jobs (no finding rests on it; the table: python -m "
        "baselines.studies.kth_ablations results/published/race-clean-laps-v1 "
        "results/published/race-clean-laps-v1-ablations)",
    ),
    "hunt-v1": (
        "robo-arena bench --tasks hunt-v1 --methods ppo ga-seed004 --seeds 3 --budget 120000 "
        "--out results/published/hunt-v1; the same with --methods cmaes openai-es (added later)",
        "hunt-v0's scale (120,000 agent-steps, 600 training epochs, 0.3 % of the task's 40,000,000) for a "
        "learning reference of the task's calibration (issue 22) and the ES cells at the GA's budget (issue 24); "
        "1-6 minutes a run beside other jobs (the ES about 1 CPU minute); no finding rests on it",
    ),
    "evade-v1": (
        "robo-arena bench --tasks evade-v1 --methods ppo ga-seed004 --seeds 3 --budget 120000 "
        "--out results/published/evade-v1; the same with --methods cmaes openai-es (added later)",
        "as hunt-v1: a learning reference of the task's calibration (issue 22) and the ES cells (issue 24); "
        "3-7 minutes a run beside other jobs; no finding rests on it",
    ),
    "race-cars-per-race-v1": (
        "robo-arena bench --tasks race-cars-per-race-v1 --methods rankga-seed000-k4 rankga-seed000-k1 --seeds 1 "
        "--out results/published/race-cars-per-race-v1; the same with --methods cmaes openai-es --seeds 3 (added later)",
        "the task itself (Table 4's protocol at 3,200 car evaluations, RankGA's first 19.5 generations; the "
        "final population judged), one seed per k (seed 000 ran 10): 720 s of CPU at k = 4, 42 minutes beside five other jobs; the ES at 8 cars "
        "a race, the same 3,200 cars (21-488 s of CPU a run); the grid of every k is "
        "docs/tasks/race-cars-per-race-v1.md's command; no finding rests on it",
    ),
    "race-cars-per-race-v2": (
        "robo-arena bench --tasks race-cars-per-race-v2 --methods cmaes openai-es --seeds 3 "
        "--out results/published/race-cars-per-race-v2",
        "CMA-ES and OpenAI-ES (issue 24) at the task's own budget, the 6,480 car evaluations of seed 000's "
        "40 RankGA generations (81 ES generations of 80, 8 cars a race; the final population judged), 3 seeds "
        "each: 178-1,064 s of CPU a run beside one other job; no finding rests on it",
    ),
    "race-cars-per-race-v2-paper": (
        "robo-arena bench --tasks race-cars-per-race-v2 --methods rankga-seed000-paper rankga-seed000-paper-decimal "
        "--seeds 5 --out results/published/race-cars-per-race-v2-paper",
        "seed 000's RankGA as Table 3 reads (and its other reading) at the paper's own budget, 40 generations "
        "(6,480 cars, 8 a race), on the task that reconstructs its set-up (issue 24); 5 seeds as the issue asks, "
        "11-17 minutes of CPU a run beside one other job (no finding rests on it)",
    ),
    "hunt-v1-paper": (
        "robo-arena bench --tasks hunt-v1 --methods coevolution-seed004-paper coevolution-seed004-paper-d10 "
        "--seeds 5 --budget 10000000 --out results/published/hunt-v1-paper",
        "seed 004's co-evolution as the paper ran it (issue 24) at 10,000,000 agent-steps, an eighth of its run's "
        "80,000,000 (500 generations of 200 pairings x 4 epochs x 200 cycles; about 1.3 % at depth 10), a budget "
        "that fits the 2 CPU hours a run that issue 24 allows (24-85 CPU minutes a run; why not more: "
        "docs/baselines/evolution.md); 5 seeds of each depth (no finding rests on it)",
    ),
    "rover-route-v0-paper": (
        "robo-arena bench --tasks rover-route-v0 --methods ga-seed002-paper --seeds 5 --budget 3300000 "
        "--out results/published/rover-route-v0-paper",
        "seed 002's GA as its text describes it at the paper's own budget (100 generations of 80 genomes, each "
        "in both beacon states: 16,000 episodes of at most 200 actions of 300 ms; the preset returns after "
        "generation 100, before the 3,300,000 agent-steps), 5 seeds as issue 24 asks; 19-21 minutes of CPU a run "
        "beside one other job",
    ),
    "race-clean-laps-v1-ppo-kth": (
        "robo-arena bench --tasks race-clean-laps-v1 --methods ppo-kth --seeds 10 "
        "--out results/published/race-clean-laps-v1-ppo-kth",
        "PPO with seed 003's kth reward on the task itself (100 clean laps, the harness's 40,000,000 agent-steps), "
        "seed 003 Table 4.1's 10 seeds; one run at a time beside other jobs, 51 and 92 minutes a run: the two "
        "seeds that finished (no finding rests on it: a censored run at this budget needs about 4 CPU hours, "
        "so the cell of 10 seeds is race-clean-laps-v1-ppo-kth-20k's, at the GA's cost budget)",
    ),
    "race-clean-laps-v1-ppo-kth-20k": (
        "robo-arena bench --tasks race-clean-laps-v1 --methods ppo-kth --seeds 10 --cost-budget 20000 "
        "--out results/published/race-clean-laps-v1-ppo-kth-20k",
        "PPO with seed 003's kth reward on the task itself, seed 003 Table 4.1's 10 seeds, each stopped once its "
        "cost can no longer come out below 20,000 cars (--cost-budget: the GA cell's 2,000 generations of 10, so "
        "both methods get the same budget in the cost's units; seed 003's longest PPO run cost 7,054); 3-34 "
        "minutes of CPU a run, two at a time (docs/tasks/race-clean-laps-v1.md)",
    ),
    "race-sb3-offpolicy": (
        "for s in 1 2 3: robo-arena bench --tasks race-clean-laps-v0 --target 1 --methods sac dqn td3 --seeds $s "
        "--budget 40000 --out results/published/race-sb3-offpolicy; then robo-arena bench --tasks "
        "race-cars-per-race-v0 --methods sac td3 --seeds 3 --budget 40000 (same folder)",
        "SB3's SAC, TD3 and DQN (issue 24) at an equal budget of 40,000 agent-steps a run (4 % of the published "
        "PPO grid's; SAC and TD3 about 100 s of CPU a run, 7-10 minutes beside the other jobs of the 2-core "
        "machine; DQN a third of that): 3 seeds each on race-clean-laps-v0[target=1]; on race-cars-per-race-v0 "
        "40,000 agent-steps over 16 single-car copies is 2,500 steps a copy, less than one race's 3,600-step "
        "limit, so no race ended (no finding rests on it; docs/baselines/sb3_offpolicy.md)",
    ),
}

# How our conditions differ from the papers' (physics, budget, target), per finding.
SEED003_DIFFERS = (
    "physics: a 1.2 t single-track car with a friction circle, not seed 003's kinematic car (issue 22)",
    "target: one clean lap, not 100",
    "budget: 1,000,000 agent-steps a run, where seed 003 ran each method until 100 clean laps",
)
# race-clean-laps-v1 is seed 003's task as the paper sets it (kinematic car, 7 raw lasers, its actions,
# 100 clean laps, its GA's operators), but on a circuit of ours: the paper gives no dimensions.
SEED003_V1_DIFFERS = (
    "track: our reconstruction of seed 003's circuit (its dimensions ours, the paper gives none), on which "
    "1 of 200 random networks already drives 2 clean laps (docs/tasks/race-clean-laps-v1.md)",
)
SEED003_V1_PPO_DIFFERS = SEED003_V1_DIFFERS + (
    "PPO: SB3's with PPO_DEFAULTS[\"race_v0\"] (2 x 8 cars, 256-step rollouts, 2 x 64 tanh networks), not "
    "ML-Agents' PPO, whose settings seed 003 does not give",
    "budget: both methods stop at a cost of 20,000 cars (the GA after its 2,000 generations of 10, PPO by "
    "--cost-budget 20000), where seed 003 ran each until 100 clean laps (its longest runs: 18,712 cars for "
    "the GA, 7,054 for PPO, both below it)",
)
HUNT_BUDGET = "budget: 120,000 agent-steps (300 training epochs), not seed 004's 500 generations of 100"
SEED001_BUDGET = "budget: 300,000 agent-steps, about 50 of seed 001's 200 generations"

FINDINGS: tuple[Finding, ...] = (
    Finding("seed003-ga-vs-ppo", "seed 003", "GA needs fewer crashed cars than PPO, with a larger spread",
            "GA 3005 cars (10 runs, 819-6559), PPO 3763 (2934-7054), on their track, 100 clean laps",
            ("race-clean-laps-v0",),
            seed003_ga_vs_ppo, differs=SEED003_DIFFERS, evolved_claim=True),
    Finding("seed003-cars-per-generation", "seed 003", "10 cars a generation beat 5",
            "GA 3005 cars with 10 cars a generation, 10,851 with 5", ("race-clean-laps-v0",),
            seed003_cars_per_generation, differs=SEED003_DIFFERS, evolved_claim=True),
    Finding("seed003-ga-vs-ppo-v1", "seed 003", "GA needs fewer crashed cars than PPO (the reconstructed task)",
            "GA 3005 cars (10 runs, 819-6559), PPO 3763 (2934-7054), on their track, 100 clean laps",
            ("race-clean-laps-v1", "race-clean-laps-v1-ppo-kth-20k"),
            seed003_ga_vs_ppo_v1, differs=SEED003_V1_PPO_DIFFERS, evolved_claim=True),
    Finding("seed003-cars-per-generation-v1", "seed 003", "10 cars a generation beat 5 (the reconstructed task)",
            "GA 3005 cars with 10 cars a generation, 10,851 with 5", ("race-clean-laps-v1",),
            seed003_cars_per_generation_v1, differs=SEED003_V1_DIFFERS, evolved_claim=True),
    Finding("seed000-cars-per-race", "seed 000", "finishing collapses as cars per race rise from 1 to 16",
            "Table 4: with 1, 2, 4 cars per race the best car finished (8, 10, 4 solutions); with 8 and 16 "
            "none did (1.465 km and 1.612 km left)", ("race-cars-per-race-v0",),
            seed000_cars_per_race, evolved_claim=True, differs=(
                "physics: our `oval` has two 159 m-radius turns that need no braking and lets cars ride the wall "
                "(finishers' damage 7,000-9,000, Table 4's 19-796), not the A-Speedway's four curves",
                "budget: 1,000,000 agent-steps and a stop at the first finisher, not Table 4's final population "
                "after 40 generations of 80 genomes",
            )),
    Finding("seed004-obstacles-favour-prey", "seed 004", "the obstacle arena favours the prey",
            "Fig. 12: \"the environment is totally favourable for the prey\"", ("predator-prey-arena-v0",),
            seed004_obstacles_favour_prey, evolved_claim=True, fixed_data_only=True),
    Finding("seed004-light-bbr", "seed 004", "ambient-light sensors help the predator (fixed behaviour)",
            "Fig. 11: \"the predator that used the ambient light sensor gathers more fitness\"",
            ("predator-prey-arena-v0",),
            seed004_light_helps_predator_bbr, evolved_claim=True, fixed_data_only=True),
    Finding("seed004-light-evolved", "seed 004", "ambient-light sensors help the predator (evolved)",
            "Fig. 11 (setup B vs A): \"the predator that used the ambient light sensor gathers more fitness\"",
            ("hunt-v0",),
            seed004_light_helps_predator_ga, evolved_claim=True, differs=(HUNT_BUDGET,)),
    Finding("seed004-depth", "seed 004", "a depth-10 hall of fame is steadier than depth 1",
            "after Nolfi & Floreano (1998): fitness against more ancestral opponents \"provides more stable "
            "behaviors\"", ("coevolution-seed004",),
            seed004_depth_steadier, evolved_claim=True, differs=(
                "budget: population 10, 12 generations, 2 epochs a pairing (seed 004: 100, 500, 4)",)),
    Finding("seed004-modular", "seed 004", "the modular network does worse",
            "Figs 11 and 13 (setup C vs B, both with light sensors): \"the modular architecture didn't cope well\"",
            ("hunt-v0",),
            seed004_modular_worse, evolved_claim=True, differs=(HUNT_BUDGET,)),
    Finding("seed002-bbr-vs-ga", "seed 002", "BBR completes both routes, the GA is less reliable",
            "the BBR's \"work objectives were successfully achieved, with the preset endpoint reached within 5 "
            "minutes\"; the evolved robot, \"after initially failing to overcome an obstacle, ... becomes stuck "
            "against it\" (Fig. 10)", ("rover-route-v0",), seed002_bbr_vs_ga, evolved_claim=True, differs=(
                "budget: 300,000 agent-steps, about 2 of seed 002's 100 generations of 80 genomes",)),
    Finding("seed001-mutation", "seed 001", "controlled (PARTIAL) and uncontrolled (TOTAL) mutation differ little",
            "Fig. 4 (PNN with total and controlled mutation); §3 also says controlled mutation and/or "
            "pre-selected signs \"evolved better than others\"", ("phototaxis-v0",),
            seed001_mutation, evolved_claim=True, differs=(SEED001_BUDGET,)),
    Finding("seed001-presel", "seed 001", "pre-selected signs (PRESEL) help",
            "Fig. 3: TRNN_PRESEL_MUTPAR best, TRNN_RND_MUTPAR worst of the controllers studied", ("phototaxis-v0",),
            seed001_presel, evolved_claim=True, differs=(SEED001_BUDGET,)),
    Finding("seed001-trnn-vs-pnn-paper", "seed 001",
            "TRNN_PRESEL_MUTPAR evolves better than the PNN (the paper's presets at the paper's budget)",
            "§3 and Fig. 3: TRNN_PRESEL_MUTPAR the best of the seven FFNN and PNN controllers studied; Fig. 4 "
            "compares it with the two PNN configurations", ("phototaxis-v0-paper",),
            seed001_trnn_vs_pnn_paper, evolved_claim=True, differs=(
                "signs: the TRNN's a-priori signs are ours (a Braitenberg design; the paper does not print its)",
                "measure: training episodes until 90 % of 20 new layouts are reached (the task's), where seed 001 "
                "plots fitness per generation of one typical run (Figs 3-4)",
            )),
    Finding("generalisation", "SPEC §1", "a driver that knows only one track does not generalise",
            "not measurable in the single-track papers", ("generalisation-v0",),
            generalisation),
)

PAPER_FINDINGS = FindingSet(FINDINGS, SCALE, source="baselines/findings.py")
