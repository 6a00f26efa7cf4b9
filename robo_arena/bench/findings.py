"""Findings: claims of a paper re-measured from committed results files, and the verdict rules.

A :class:`Finding` names a claim of one of the seed papers, where our data for it lives
(a grid of the harness under ``results/published/<task>/`` or a study's JSON lines), the ways
our conditions differ from the paper's, and a function that turns those records into a
:class:`Measurement`: what we measured, over how many runs (n), the interval or test the
verdict rests on, a figure and a verdict (:data:`DECISION_RULES` states the rules):

* ``held`` / ``not held`` — the data decide for or against the claim;
* ``inconclusive`` — they cannot decide;
* ``not comparable`` — our conditions differ from the paper's (physics, budget, target, or a
  claim about evolved controllers measured on fixed behaviours only): what our data say is
  shown, but it neither confirms nor refutes the paper;
* ``not run`` — the grid or study is not in the results; the finding says why.

Costs of runs that did not reach their target are censored (lower bounds) and are judged by
the log-rank test on Kaplan-Meier curves; success counts by Fisher's exact test; scores by
Welch's t interval (:mod:`robo_arena.bench.stats`). There is no resampling, so the page is a
pure function of the results files: :func:`robo_arena.bench.results_page.write_results_page`
rebuilds ``docs/results.md`` byte for byte.

The harness itself names no paper, method or finding. A package registers its findings with
:func:`robo_arena.bench.registry.register_findings` (a :class:`FindingSet`: the findings, how
each results folder was made, and the file a reader edits), from the function its
``robo_arena.methods`` entry point names (:func:`baselines.registration.register` registers
:mod:`baselines.findings`); the results page reads
:func:`robo_arena.bench.registry.registered_findings`. The helpers below (verdicts, formatting,
figures, :func:`compare_costs`, :func:`compare_scores`) are what a finding's measure uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from scipy import stats

from robo_arena.bench.grid import load_results
from robo_arena.bench.stats import (
    budget_pairs,
    compare_success,
    compare_survival,
    iqm,
    kaplan_meier,
    km_median,
    probability_of_improvement,
    wilson_interval,
)

HELD, NOT_HELD, INCONCLUSIVE, NOT_COMPARABLE, NOT_RUN = "held", "not held", "inconclusive", "not comparable", "not run"
VERDICTS = (HELD, NOT_HELD, INCONCLUSIVE, NOT_COMPARABLE, NOT_RUN)
EQUIVALENCE_MARGIN = 0.2  # "differ little": the difference of mean scores lies within +-0.2
ALPHA = 0.025  # each one-sided test (two-sided 5 %)
BUDGET_SHARE = 0.5  # a budget below half the paper's makes a finding not comparable

DECISION_RULES = (
    f"**Cost claims** (\"A needs less to reach the target than B\"): a run that did not reach the target "
    "has a censored cost (a lower bound), so costs are compared by the one-sided log-rank test of the two "
    f"Kaplan-Meier curves of cost to success: **held** when A's curve is lower at p < {ALPHA}, **not held** "
    f"when B's is, **inconclusive** otherwise or when no run of either reached the target. Fisher's exact "
    "test of the success counts is shown beside it.",
    f"**Success claims** (\"A succeeds more often than B\"): Fisher's exact test, one-sided, p < {ALPHA}; each "
    "rate with its 95 % Wilson interval.",
    "**Score claims** (\"A scores higher than B\"): the 95 % Welch t interval of the difference of mean scores "
    "lies above 0 (held), below 0 (not held), or straddles it (inconclusive); for \"differ little\" the "
    f"interval must lie within ±{EQUIVALENCE_MARGIN} (held), wholly outside it (not held). The interquartile "
    "mean and the probability of improvement (rliable's formulas) are shown beside it.",
    "**not comparable** overrides the data's verdict when our conditions differ from the paper's: other "
    f"physics or track, another target, a budget below {BUDGET_SHARE:.0%} of the paper's, or a claim about "
    "evolved controllers measured on fixed behaviours (BBR) only; the data's verdict is still shown as "
    "\"our data: ...\". **not run**: the data is not here, with the reason.",
)


@dataclass(frozen=True)
class Measurement:
    ours: str  # what we measured, in one sentence
    n: str  # runs behind it
    ci: str  # the interval or test the verdict rests on
    verdict: str
    detail: tuple[str, ...] = ()  # further lines for the finding's section
    figure: Path | None = None
    data_verdict: str | None = None  # what the data say, where the verdict is "not comparable"
    why_not_comparable: str | None = None


@dataclass(frozen=True)
class Finding:
    id: str
    paper: str
    claim: str
    reference: str  # the paper's own figures
    sources: tuple[str, ...]  # results folders it reads (under results/published/; the set's scale says how made)
    measure: Callable[["Data", Path], Measurement]
    differs: tuple[str, ...] = ()  # how our conditions differ from the paper's ("axis: ours vs theirs")
    evolved_claim: bool = False  # the paper's claim is about evolved (trained) controllers
    fixed_data_only: bool = False  # our data come from fixed behaviours (BBR) only

    def differences(self) -> tuple[str, ...]:
        controllers = ("controllers: the paper's claim is about evolved controllers, our data are fixed "
                       "behaviours (BBR) only",) if self.evolved_claim and self.fixed_data_only else ()
        return (*controllers, *self.differs)

    def assess(self, data: "Data", figure: Path) -> Measurement:
        """The measurement, with "not comparable" where our conditions differ from the paper's."""
        m = self.measure(data, figure)
        differences = self.differences()
        if m.verdict == NOT_RUN or not differences:
            return m
        return Measurement(m.ours, m.n, m.ci, NOT_COMPARABLE, m.detail, m.figure, data_verdict=m.verdict,
                           why_not_comparable="; ".join(differences))


class Data:
    """The records of the published results, by folder name."""

    def __init__(self, root):
        root = Path(root)
        self.root = root / "published" if (root / "published").is_dir() else root

    def records(self, folder: str) -> list[dict]:
        return load_results(self.root / folder)

    def grid(self, folder: str, method: str) -> list[dict]:
        """One method's runs of a grid, in seed order."""
        return sorted((r for r in self.records(folder) if r.get("method") == method), key=lambda r: r["seed"])


# ---------------------------------------------------------------------------------------------
# statistics


def mean_difference(a, b, paired: bool = False) -> tuple[float, float, float]:
    """mean(a) - mean(b) and its 95 % t interval (Welch's for independent samples, the paired t
    interval for paired ones). The interval is NaN where the samples cannot estimate a spread
    (fewer than two runs, or every value equal)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    diff = float(a.mean() - b.mean())
    spread = np.ptp(a - b) > 0 if paired else (np.ptp(a) > 0 or np.ptp(b) > 0)
    if min(len(a), len(b)) < 2 or not spread:
        return diff, float("nan"), float("nan")
    test = stats.ttest_rel(a, b) if paired else stats.ttest_ind(a, b, equal_var=False)
    interval = test.confidence_interval(0.95)
    return diff, float(interval.low), float(interval.high)


def mean_interval(values) -> tuple[float, float]:
    """The 95 % t interval of a mean (NaN without spread)."""
    values = np.asarray(values, float)
    if len(values) < 2 or np.ptp(values) == 0:
        return float("nan"), float("nan")
    interval = stats.ttest_1samp(values, 0.0).confidence_interval(0.95)
    return float(interval.low), float(interval.high)


def directional_verdict(low: float, high: float) -> str:
    """For a claim that the difference is positive (NaN bounds: inconclusive)."""
    if low > 0:
        return HELD
    if high < 0:
        return NOT_HELD
    return INCONCLUSIVE


def equivalence_verdict(low: float, high: float, margin: float = EQUIVALENCE_MARGIN) -> str:
    if -margin <= low and high <= margin:
        return HELD
    if low > margin or high < -margin:
        return NOT_HELD
    return INCONCLUSIVE


def p_value_verdict(p_for: float, p_against: float) -> str:
    """From one-sided p-values for the claim and against it."""
    if p_for < ALPHA:
        return HELD
    if p_against < ALPHA:
        return NOT_HELD
    return INCONCLUSIVE


def best_evaluation(record: dict) -> float:
    """The best score of a run's evaluations (0 when it never offered a controller)."""
    return max((e[3] for e in record.get("evaluations") or ()), default=0.0)


def fmt_number(value: float, digits: int = 2) -> str:
    text = f"{value:,.{digits}f}"
    return "0" + text[2:] if text.startswith("-0") and float(text) == 0 else text


def fmt_p(value: float) -> str:
    return "< 0.001" if value < 0.001 else f"= {value:.3f}"


def fmt_interval(low: float, high: float, digits: int = 2) -> str:
    if np.isnan(low) or np.isnan(high):
        return "[no spread]"
    return f"[{fmt_number(low, digits)}, {fmt_number(high, digits)}]"


def fmt_mean_ci(values, digits: int = 2) -> str:
    return f"{fmt_number(float(np.mean(values)), digits)} {fmt_interval(*mean_interval(values), digits)}"


def fmt_rate(successes: int, runs: int) -> str:
    low, high = wilson_interval(successes, runs)
    return f"{successes}/{runs} [{low:.2f}, {high:.2f}]"


def fmt_km_median(records) -> str:
    median = km_median(kaplan_meier([r["cost"] for r in records], [r["solved"] for r in records]))
    censored = sum(not r["solved"] for r in records)
    if median is None:
        return f"median not reached ({censored} of {len(records)} censored)"
    return f"median {fmt_number(median, 0)}" + (f" ({censored} of {len(records)} censored)" if censored else "")


# ---------------------------------------------------------------------------------------------
# figures


def new_figure(width: float = 6.4, height: float = 3.6):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=100)


def save_figure(figure, path: Path) -> Path:
    """Saved without the matplotlib version in the PNG, so a rebuild rewrites the same bytes."""
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(path, metadata={"Software": None})
    return path


def strip_plot(groups: dict[str, list[float]], ylabel: str, title: str, path: Path, hline=None) -> Path:
    """One column of dots per group with its mean and 95 % t interval (where there is spread)."""
    figure = new_figure()
    axes = figure.add_subplot()
    for i, (name, values) in enumerate(groups.items()):
        values = np.asarray(values, float)
        jitter = np.linspace(-0.12, 0.12, len(values)) if len(values) > 1 else np.zeros(1)
        axes.plot(i + jitter, values, "o", color=f"C{i}", alpha=0.6)
        low, high = mean_interval(values)
        if np.isnan(low):
            axes.plot(i + 0.3, values.mean(), "s", color="black")
        else:
            axes.errorbar(i + 0.3, values.mean(), yerr=[[values.mean() - low], [high - values.mean()]], fmt="s",
                          color="black", capsize=4)
    if hline is not None:
        axes.axhline(hline, color="grey", linestyle="--", linewidth=1)
    axes.set_xticks(range(len(groups)), list(groups), fontsize="small")
    axes.set_ylabel(ylabel)
    axes.set_title(title, fontsize="medium")
    return save_figure(figure, path)


# ---------------------------------------------------------------------------------------------
# measurements


def not_run(missing: str) -> Measurement:
    return Measurement(ours=f"not run here: {missing}", n="0", ci="—", verdict=NOT_RUN)


def survival_plot(groups: dict[str, list[dict]], xlabel: str, title: str, path: Path) -> Path:
    """The Kaplan-Meier curves of cost to success, one step line per method."""
    figure = new_figure()
    axes = figure.add_subplot()
    for i, (name, records) in enumerate(groups.items()):
        curve = kaplan_meier([r["cost"] for r in records], [r["solved"] for r in records])
        solved = sum(r["solved"] for r in records)
        axes.step([0.0, *curve.costs], [1.0, *curve.unsolved], where="post", color=f"C{i}",
                  label=f"{name} ({solved}/{len(records)} reached the target)")
        censored = [r["cost"] for r in records if not r["solved"]]
        axes.plot(censored, [curve.at(c) for c in censored], "|", color=f"C{i}", markersize=10)
    axes.set_ylim(-0.03, 1.03)
    axes.set_xlabel(f"{xlabel} (| : a run censored at the end of its budget)")
    axes.set_ylabel("fraction of runs still unsolved")
    axes.set_title(title, fontsize="medium")
    axes.legend(fontsize="small")
    return save_figure(figure, path)


def _budgets_text(runs: dict[str, list[dict]]) -> str:
    """"Budget N agent-steps per run", naming each method's budgets where they differ (a cost
    budget too, where a run had one)."""
    def text(records) -> str:
        return ", ".join(f"{b:,} agent-steps" + ("" if c is None else f" or a cost of {c:,}")
                         for b, c in budget_pairs(records))

    texts = {name: text(records) for name, records in runs.items()}
    if len(set(texts.values())) == 1:
        return f"Budget {next(iter(texts.values()))} per run"
    return "Budget per run: " + "; ".join(f"{name} {value}" for name, value in texts.items())


def compare_costs(data: Data, folder: str, better: str, worse: str, figure: Path, label: str,
                  spread: bool = False, worse_folder: str | None = None) -> Measurement:
    """Claim: ``better`` costs less than ``worse`` to reach the task's target. A run that never
    reached it has a censored cost, so the claim is judged by the log-rank test of the two
    Kaplan-Meier curves of cost to success; Fisher's exact test of the success counts beside.
    ``worse_folder``: where ``worse``'s runs are, if not in ``folder`` (the same task's grid)."""
    worse_folder = worse_folder or folder
    a, b = data.grid(folder, better), data.grid(worse_folder, worse)
    if not a or not b:
        missing, where = (better, folder) if not a else (worse, worse_folder)
        return not_run(f"no runs of {missing} in results/published/{where}/")
    if {r["task"] for r in a} != {r["task"] for r in b}:
        raise ValueError(f"{better} and {worse} ran other tasks: {sorted({r['task'] for r in a + b})}")
    cost_a, cost_b = [r["cost"] for r in a], [r["cost"] for r in b]
    flags_a, flags_b = [bool(r["solved"]) for r in a], [bool(r["solved"]) for r in b]
    solved_a, solved_b = sum(flags_a), sum(flags_b)
    more, less = compare_success(solved_a, len(a), solved_b, len(b))
    logrank = compare_survival(cost_a, flags_a, cost_b, flags_b)
    task = a[0]["task"]
    detail = [
        f"{_budgets_text({better: a, worse: b})}; a run that did not reach the target "
        "is censored: what it cost in the whole budget is a lower bound of its cost, never averaged as if solved.",
        f"Reached the target (95 % Wilson): {better} {fmt_rate(solved_a, len(a))}, {worse} {fmt_rate(solved_b, len(b))}; "
        f"Fisher's exact test, one-sided: {better} more often p {fmt_p(more)}, less often p {fmt_p(less)}.",
    ]
    if logrank is None:
        verdict = INCONCLUSIVE
        if solved_a + solved_b == 0:
            ci = "log-rank: no run of either reached the target"
            detail.append("Why not decided: no run of either method reached the target, so neither cost is known "
                          "(both are only bounded from below).")
        else:
            ci = "log-rank: no run reached the target while runs of both were at risk"
            detail.append("Why not decided: every run of one method was censored below the costs at which the "
                          "other's runs reached the target, so the curves cannot be compared.")
    else:
        cheaper, dearer = logrank
        verdict = p_value_verdict(cheaper, dearer)
        ci = f"log-rank, one-sided: {better} cheaper p {fmt_p(cheaper)}, dearer p {fmt_p(dearer)}"
    if spread:
        solved_costs = {name: [c for c, ok in zip(costs, flags) if ok]
                        for name, costs, flags in ((better, cost_a, flags_a), (worse, cost_b, flags_b))}
        detail.append("Spread of the solved runs' costs (standard deviation): " + ", ".join(
            f"{name} {fmt_number(float(np.std(c, ddof=1)), 0)}" if len(c) > 1 else f"{name} — ({len(c)} solved)"
            for name, c in solved_costs.items()) + "; the verdict judges the cost to success only (too few runs "
            "to test a difference of spreads).")
    ours = (f"{label} to reach the target on `{task}` (Kaplan-Meier): {better} {fmt_km_median(a)}, "
            f"{worse} {fmt_km_median(b)}")
    figure = survival_plot({better: a, worse: b}, label, task, figure)
    return Measurement(ours, f"{len(a)} + {len(b)}", ci, verdict, tuple(detail), figure)


def compare_scores(data: Data, folder: str, better: str, worse: str, figure: Path, label: str,
                   equivalent: bool = False, score=best_evaluation) -> Measurement:
    """Claim: ``better`` scores higher than ``worse`` (or, ``equivalent``, that they differ by
    less than :data:`EQUIVALENCE_MARGIN`)."""
    a, b = data.grid(folder, better), data.grid(folder, worse)
    if not a or not b:
        return not_run(f"no runs of {better if not a else worse} in results/published/{folder}/")
    score_a, score_b = [score(r) for r in a], [score(r) for r in b]
    diff, low, high = mean_difference(score_a, score_b)
    verdict = equivalence_verdict(low, high) if equivalent else directional_verdict(low, high)
    ours = (f"{label} on `{a[0]['task']}`: {better} {fmt_mean_ci(score_a)}, {worse} {fmt_mean_ci(score_b)}")
    detail = [f"Budget {a[0]['budget']:,} agent-steps per run; score = {label}; intervals: 95 % t (Welch's for "
              "the difference).",
              f"Interquartile mean: {better} {fmt_number(iqm(score_a))}, {worse} {fmt_number(iqm(score_b))}; probability that "
              f"a {better} run scores higher than a {worse} run: {fmt_number(probability_of_improvement(score_a, score_b))}."]
    if equivalent:
        detail.append(f"\"Differ little\" is read as: the 95 % interval of the difference lies within "
                      f"±{EQUIVALENCE_MARGIN}.")
    if np.isnan(low):
        detail.append("Why not decided: every run scored the same, so no interval can be estimated.")
    figure = strip_plot({better: score_a, worse: score_b}, label, a[0]["task"], figure,
                         hline=a[0].get("target"))
    return Measurement(ours, f"{len(a)} + {len(b)}", f"{better} − {worse}: {fmt_number(diff)} {fmt_interval(low, high)}",
                       verdict, tuple(detail), figure)


# ---------------------------------------------------------------------------------------------
# the registry of findings


@dataclass(frozen=True)
class FindingSet:
    """What a package contributes to the results page.

    * ``findings``: measured and shown in this order;
    * ``scale``: published folder name -> (the command that made it, why at that scale);
    * ``source``: the file a reader edits to change them (named on the page).
    """

    findings: tuple[Finding, ...]
    scale: dict[str, tuple[str, str]] = field(default_factory=dict)
    source: str = ""
