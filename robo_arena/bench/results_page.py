"""``docs/results.md``: the published numbers and the papers' findings, rebuilt from results files.

``robo-arena report results/`` calls :func:`write_results_page`, which reads every published
folder (``results/published/<grid or study>/results.jsonl``), measures every registered finding
(:func:`robo_arena.bench.findings.registered_findings`), and writes the page and its figures
(``docs/results_figures/``). The page is a pure function of those files: rebuilding it from a
clean checkout gives the committed page byte for byte (a test checks it), so every number on
it can be traced to the JSON lines it came from.

:func:`headline_table` is the table of every published grid (one row per task and method); the
README carries a copy between ``<!-- headline:start -->`` and ``<!-- headline:end -->``, kept
equal by a test.
"""

from __future__ import annotations

import os
from pathlib import Path

from robo_arena.bench.findings import DECISION_RULES, VERDICTS, Data, Finding, Measurement
from robo_arena.bench.grid import cost_name, load_results
from robo_arena.bench.registry import registered_findings
from robo_arena.bench.stats import budget_pairs, budgets_apart, summarise

FIGURES = "results_figures"

SUMMARIES = (
    "A run's learning cost is what the monitor counted until the run reached its task's target. A run that "
    "spent its budget first is *censored*: its count at the end of the budget is a lower bound of its cost, "
    "so it is never averaged with solved runs as if it had succeeded. Per task and method the reports give:",
    "",
    "- the success rate k/n with its 95 % Wilson interval (`scipy.stats.binomtest(k, n).proportion_ci`);",
    "- the censoring count (runs that did not reach the target);",
    "- the Kaplan-Meier median cost, from the fraction of runs still unsolved after each cost "
    "(`scipy.stats.ecdf` on `CensoredData`): the smallest cost at which at most half the runs are still "
    "unsolved, or \"not reached\" when more than half are censored first;",
    "- the restricted mean cost (RMST): the area under that curve from 0 to a horizon, here the largest cost "
    "observed in the cell (the report states it): the plain mean when every run is solved, a lower bound of "
    "the mean otherwise; a cell with no solved run shows none;",
    "- a survival figure per task: the fraction of runs still unsolved against the cost, one step line per "
    "method, with the censored runs marked.",
    "",
    "Methods are compared by the log-rank test of their Kaplan-Meier curves and Fisher's exact test of their "
    "success counts; scores (not censored) by Welch's t interval, with the interquartile mean and the "
    "probability of improvement of rliable (Agarwal et al., NeurIPS 2021) computed with scipy. No "
    "percentile bootstrap is used: on 3 to 10 runs, or on 0/1 outcomes, it gives intervals of zero width.",
)
HEADLINE_START, HEADLINE_END = "<!-- headline:start -->", "<!-- headline:end -->"


def grid_folders(root) -> list[Path]:
    """Published folders holding harness grids (records with a ``task``), in name order."""
    data = Data(root)
    if not data.root.is_dir():
        return []
    return [folder for folder in sorted(p for p in data.root.iterdir() if p.is_dir())
            if any("task" in r and "method" in r for r in load_results(folder))]


def headline_table(root) -> str:
    """Every published grid: success rate (Wilson interval) and the Kaplan-Meier median learning
    cost per (task, method); a cell where more than half the runs never reached the target shows
    "not reached" with its censoring count, never a mean."""
    lines = [
        "| task | method | runs | reached the target [95% Wilson] | median learning cost (Kaplan-Meier) "
        "| budget (agent-steps) |",
        "|---|---|---|---|---|---|",
    ]
    for folder in grid_folders(root):
        results = budgets_apart(load_results(folder))
        runs, cost_names = {}, {r["task"]: cost_name(r).replace("_", " ") for r in results}
        for r in results:
            runs.setdefault((r["task"], r["method"]), []).append(r)
        for s in summarise(results):
            budget = ", ".join(f"{b:,}" + ("" if c is None else f" (or a cost of {c:,})")
                               for b, c in budget_pairs(runs[(s.task, s.method)]))
            median = (f"{s.km_median:,.0f} {cost_names[s.task]}" if s.km_median is not None
                      else f"not reached ({s.censored} censored)")
            if s.km_median is not None and s.censored:
                median += f" ({s.censored} censored)"
            lines.append(
                f"| `{s.task}` | {s.method} | {s.runs} | {s.solved}/{s.runs} "
                f"[{s.success_low:.0%}, {s.success_high:.0%}] | {median} | {budget} |"
            )
    return "\n".join(lines)


def _summary_row(finding: Finding, m: Measurement) -> str:
    def cell(text: str) -> str:
        return text.replace("|", "\\|").replace("\n", " ")

    return (f"| {finding.paper} | [{cell(finding.claim)}](#{finding.id}) | {cell(m.ours)} | {cell(m.n)} | "
            f"{cell(m.ci)} | {verdict_text(m)} |")


def verdict_text(m: Measurement) -> str:
    """The verdict in bold; for "not comparable", what our data say beside it."""
    return f"**{m.verdict}**" + (f" (our data: {m.data_verdict})" if m.data_verdict else "")


def _section(finding: Finding, m: Measurement, page_dir: Path) -> list[str]:
    lines = [f"### {finding.paper}: {finding.claim} {{#{finding.id}}}", "",
             f"*Paper:* {finding.reference}.", "", f"*Ours:* {m.ours}.", "",
             f"*n:* {m.n}; *interval or test:* {m.ci}; *verdict:* {verdict_text(m)}.", ""]
    if m.why_not_comparable:
        lines += [f"*Why not comparable:* {m.why_not_comparable}.", ""]
    for line, following in zip(m.detail, (*m.detail[1:], "")):
        lines.append(line)
        if not (line.startswith("|") and following.startswith("|")):  # a table's rows stay together
            lines.append("")
    if m.figure is not None:
        lines += [f"![{finding.id}]({Path(os.path.relpath(m.figure, page_dir)).as_posix()})", ""]
    sources = ", ".join(f"`results/published/{s}/`" for s in finding.sources)
    lines += [f"*Data:* {sources} (how it was made and why at that scale: [Scale](#scale)).", ""]
    return lines


def render_results_page(root, page: Path) -> str:
    """The page's Markdown (figures are written next to it, under ``results_figures/``)."""
    page = Path(page)
    figure_dir = page.parent / FIGURES
    data = Data(root)
    sets = registered_findings()
    scale = {name: made for finding_set in sets for name, made in finding_set.scale.items()}
    edit = " or ".join(finding_set.source for finding_set in sets if finding_set.source) or "the registered findings"
    measured = [(finding, finding.assess(data, figure_dir / f"{finding.id}.png"))
                for finding_set in sets for finding in finding_set.findings]
    counts = {v: sum(m.verdict == v for _, m in measured) for v in VERDICTS}
    lines = [
        "# Results",
        "",
        "<!-- Generated by `robo-arena report results/` from the files under results/published/; "
        f"do not edit by hand: edit {edit} or add results, then rebuild. -->",
        "",
        "The source papers' findings, re-measured on robo_arena with the harness, at the scale a 2-core "
        "laptop allows in a session (budgets are stated per finding; most are far below the papers'). "
        "Every number on this page is computed from the JSON lines committed under `results/published/`; "
        "`robo-arena report results/` rebuilds this page byte for byte.",
        "",
        "## Decision rules {#rules}",
        "",
        "Fixed before the numbers below (`robo_arena/bench/findings.py`); every test is one-sided at the level "
        "stated, so a verdict in either direction has a 5 % two-sided error rate.",
        "",
        *(f"- {rule}" for rule in DECISION_RULES),
        "",
        "## How the numbers are summarised {#summaries}",
        "",
        *SUMMARIES,
        "",
        "Tally: " + ", ".join(f"{n} {v}" for v, n in counts.items()) + f" of {len(measured)} findings.",
        "",
        "## Findings",
        "",
        "| paper | finding | our measurement | n | interval or test | verdict |",
        "|---|---|---|---|---|---|",
        *(_summary_row(f, m) for f, m in measured),
        "",
        "## Published grids",
        "",
        "Per task and method: the runs that reached the target (k/n, 95 % Wilson interval) and the Kaplan-Meier "
        "median learning cost as the harness counts it (\"not reached\" when more than half the runs spent "
        "their budget first; the censored runs are counted). Each grid's own report, with the restricted mean "
        "cost, survival curves, box plots and learning curves, is `results/published/<task>/report.md`.",
        "",
        headline_table(root),
        "",
        "## The findings one by one",
        "",
    ]
    for finding, m in measured:
        lines += _section(finding, m, page.parent)
    present = [name for name in scale if (data.root / name).is_dir()]
    lines += ["## Scale {#scale}", "",
              "What made each published folder, and why at that scale. Re-running a command skips the runs "
              "already in the folder, so a grid can be extended (more seeds, another method) in a later session.",
              "", "| folder | command | scale |", "|---|---|---|"]
    lines += [f"| `{name}/` | `{scale[name][0]}` | {scale[name][1]} |" for name in present]
    unlisted = sorted(p.name for p in data.root.iterdir() if p.is_dir() and p.name not in scale) \
        if data.root.is_dir() else []
    lines += [f"| `{name}/` | (not described in `{edit}`) | |" for name in unlisted]
    return "\n".join(lines).rstrip("\n") + "\n"


def write_results_page(root, page="docs/results.md") -> Path:
    page = Path(page)
    page.parent.mkdir(parents=True, exist_ok=True)
    text = render_results_page(root, page)
    page.write_text(text)
    return page


def readme_headline(readme: str) -> str | None:
    """The README's copy of the headline table (None without the markers)."""
    if HEADLINE_START not in readme or HEADLINE_END not in readme:
        return None
    return readme.split(HEADLINE_START, 1)[1].split(HEADLINE_END, 1)[0].strip()

