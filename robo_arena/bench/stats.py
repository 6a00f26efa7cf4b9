"""Per (task, method) statistics of the learning cost, respecting censoring.

The cost of a run is what the monitor counted until the run reached its target. A run that
spent its budget first has a *censored* cost: what it counted by the end of the budget is only
a lower bound of what reaching the target would have cost. Censored costs are never averaged
as if the run had succeeded. Per cell (task, method), all from scipy:

* success rate ``k/n`` with its 95 % Wilson score interval (``binomtest(k, n).proportion_ci``);
* the Kaplan-Meier estimate of the fraction of runs still unsolved after a given cost
  (``ecdf`` on ``CensoredData``: solved runs are events, unsolved ones right-censored);
* the Kaplan-Meier median cost: the smallest cost at which that fraction falls to 0.5 or
  below, or *not reached* when it never does (more than half the runs censored first);
* the restricted mean cost (RMST): the area under the Kaplan-Meier curve from 0 to the horizon
  tau = the largest cost observed in the cell, i.e. the mean of min(cost, tau). It equals the
  plain mean when every run is solved and is a lower bound of the mean cost otherwise;
* the censoring count (runs that did not reach the target).

Between two methods on one task: Fisher's exact test of their success counts and the log-rank
test of their Kaplan-Meier curves (:func:`compare_success`, :func:`compare_survival`). For
scores (uncensored numbers), the interquartile mean and the probability of improvement are
the formulas of rliable (Agarwal et al., "Deep reinforcement learning at the edge of the
statistical precipice", NeurIPS 2021), written with scipy (:func:`iqm`,
:func:`probability_of_improvement`).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Survival:
    """The Kaplan-Meier curve of one cell: ``unsolved[i]`` is the fraction of runs still
    unsolved just after cost ``costs[i]`` (1 before ``costs[0]``)."""

    costs: tuple
    unsolved: tuple

    def at(self, cost: float) -> float:
        """The fraction of runs still unsolved after ``cost``."""
        index = np.searchsorted(self.costs, cost, side="right") - 1
        return 1.0 if index < 0 else float(self.unsolved[index])


@dataclass(frozen=True)
class Summary:
    task: str
    method: str
    runs: int
    solved: int
    success_rate: float
    success_low: float  # 95 % Wilson interval of the success rate
    success_high: float
    km_median: float | None  # None: not reached (the curve never falls to 0.5)
    rmst: float  # restricted mean cost to success, horizon `horizon`
    horizon: float  # the largest cost observed in the cell
    env_steps: float  # mean per run (until it stopped)
    agent_steps: float  # mean per run (until it stopped)
    wall_time: float  # mean seconds per run
    costs: tuple  # every run's cost, in seed order
    solved_flags: tuple  # every run's success, in seed order
    survival: Survival

    @property
    def censored(self) -> int:
        return self.runs - self.solved


def wilson_interval(successes: int, runs: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    interval = stats.binomtest(int(successes), int(runs)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(interval.low), float(interval.high)


def censored_data(costs, solved) -> stats.CensoredData:
    costs, solved = np.asarray(costs, float), np.asarray(solved, bool)
    return stats.CensoredData(uncensored=costs[solved], right=costs[~solved])


def kaplan_meier(costs, solved) -> Survival:
    curve = stats.ecdf(censored_data(costs, solved)).sf
    return Survival(tuple(float(c) for c in curve.quantiles), tuple(float(p) for p in curve.probabilities))


def km_median(survival: Survival) -> float | None:
    """The smallest cost after which at most half the runs are still unsolved (None: never)."""
    for cost, unsolved in zip(survival.costs, survival.unsolved):
        if unsolved <= 0.5 + 1e-12:
            return cost
    return None


def restricted_mean(survival: Survival, horizon: float) -> float:
    """Area under the Kaplan-Meier step curve from 0 to ``horizon``."""
    edges = [0.0] + [c for c in survival.costs if c < horizon] + [float(horizon)]
    return float(sum((b - a) * survival.at(a) for a, b in zip(edges[:-1], edges[1:])))


def compare_success(solved_a: int, runs_a: int, solved_b: int, runs_b: int) -> tuple[float, float]:
    """One-sided Fisher exact p-values that A succeeds more often than B, and less often."""
    table = [[solved_a, runs_a - solved_a], [solved_b, runs_b - solved_b]]
    more = stats.fisher_exact(table, alternative="greater").pvalue
    less = stats.fisher_exact(table, alternative="less").pvalue
    return float(more), float(less)


def compare_survival(costs_a, solved_a, costs_b, solved_b) -> tuple[float, float] | None:
    """One-sided log-rank p-values that A reaches the target at lower cost than B, and at
    higher cost. None when the test has no information: no run of either reached the target,
    or no run reached it while runs of both methods were still at risk."""
    if not (np.any(solved_a) or np.any(solved_b)):
        return None
    a, b = censored_data(costs_a, solved_a), censored_data(costs_b, solved_b)
    with np.errstate(invalid="ignore", divide="ignore"):
        cheaper = stats.logrank(a, b, alternative="greater").pvalue  # A's success rate per unit cost is higher
        dearer = stats.logrank(a, b, alternative="less").pvalue
    if np.isnan(cheaper) or np.isnan(dearer):
        return None
    return float(cheaper), float(dearer)


def pairwise_tests(summaries) -> list[tuple[str, str, float, float | None]]:
    """Two-sided tests between every pair of methods of one task where at least one run was
    solved: (method A, method B, Fisher's exact p of the success counts, log-rank p of the
    Kaplan-Meier curves or None where the log-rank test has no information)."""
    rows = []
    for i, a in enumerate(summaries):
        for b in summaries[i + 1:]:
            if a.solved + b.solved == 0:
                continue
            fisher = stats.fisher_exact([[a.solved, a.censored], [b.solved, b.censored]]).pvalue
            logrank = None
            with np.errstate(invalid="ignore", divide="ignore"):
                p = stats.logrank(censored_data(a.costs, a.solved_flags), censored_data(b.costs, b.solved_flags)).pvalue
            if not np.isnan(p):
                logrank = float(p)
            rows.append((a.method, b.method, float(fisher), logrank))
    return rows


def iqm(values) -> float:
    """Interquartile mean (rliable's IQM): the mean of the middle 50 %."""
    return float(stats.trim_mean(np.asarray(values, float), 0.25))


def probability_of_improvement(a, b) -> float:
    """P(a run of A scores higher than a run of B), ties counted half (rliable's formula: the
    Mann-Whitney U statistic over the number of pairs)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(stats.mannwhitneyu(a, b).statistic / (len(a) * len(b)))


def budget_pairs(records) -> list[tuple[int, int | None]]:
    """The distinct ``(budget, cost_budget)`` of ``records`` (cost budget None where a run had
    none), in order."""
    return sorted({(r["budget"], r.get("cost_budget")) for r in records}, key=lambda bc: (bc[0], bc[1] or 0))


def budget_label(result: dict) -> str:
    """``budget N`` (agent-steps), with ``, cost budget C`` where the run had one."""
    label = f"budget {result['budget']:,}"
    if result.get("cost_budget") is not None:
        label += f", cost budget {result['cost_budget']:,}"
    return label


def budgets_apart(results: list[dict]) -> list[dict]:
    """Runs of one task on different budgets (agent-steps or cost budget) are not pooled: such a
    task's runs are renamed ``task, budget N[, cost budget C]`` (a task run on one budget keeps its id)."""
    budgets = defaultdict(set)
    for result in results:
        budgets[result["task"]].add(budget_label(result))
    return [{**r, "task": f"{r['task']}, {budget_label(r)}"} if len(budgets[r["task"]]) > 1 else r
            for r in results]


def summarise(results: list[dict]) -> list[Summary]:
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for result in results:
        groups[(result["task"], result["method"])].append(result)
    summaries = []
    for (task, method), runs in sorted(groups.items()):
        runs = sorted(runs, key=lambda r: r["seed"])
        costs = np.array([r["cost"] for r in runs], dtype=float)
        solved = np.array([bool(r["solved"]) for r in runs])
        survival = kaplan_meier(costs, solved)
        low, high = wilson_interval(int(solved.sum()), len(runs))
        horizon = float(costs.max())
        summaries.append(
            Summary(
                task=task,
                method=method,
                runs=len(runs),
                solved=int(solved.sum()),
                success_rate=float(solved.mean()),
                success_low=low,
                success_high=high,
                km_median=km_median(survival),
                rmst=restricted_mean(survival, horizon),
                horizon=horizon,
                env_steps=float(np.mean([r["env_steps"] for r in runs])),
                agent_steps=float(np.mean([r["agent_steps"] for r in runs])),
                wall_time=float(np.mean([r["wall_time"] for r in runs])),
                costs=tuple(costs.tolist()),
                solved_flags=tuple(solved.tolist()),
                survival=survival,
            )
        )
    return summaries
