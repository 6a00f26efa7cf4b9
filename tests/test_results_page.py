"""docs/results.md: rebuilt exactly from the committed results, verdicts from the data."""

from pathlib import Path

import numpy as np
import pytest

from baselines.findings import PAPER_FINDINGS
from robo_arena.bench import registry
from robo_arena.bench.findings import (
    HELD,
    INCONCLUSIVE,
    NOT_COMPARABLE,
    NOT_HELD,
    NOT_RUN,
    VERDICTS,
    Data,
    Finding,
    FindingSet,
    Measurement,
    compare_costs,
    compare_scores,
    directional_verdict,
    equivalence_verdict,
    mean_difference,
    p_value_verdict,
)
from robo_arena.bench.grid import append_result
from robo_arena.bench.registry import register_findings, registered_findings
from robo_arena.bench.results_page import headline_table, readme_headline, render_results_page
from robo_arena.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_committed_results_page_is_rebuilt_byte_for_byte(tmp_path):
    committed = (ROOT / "docs" / "results.md").read_text()
    assert render_results_page(ROOT / "results", tmp_path / "results.md") == committed
    for line in committed.splitlines():  # every figure it shows was written (and is committed)
        if line.startswith("![") and "results_figures/" in line:
            name = line.split("(", 1)[1].rstrip(")")
            assert (tmp_path / name).is_file() and (ROOT / "docs" / name).is_file(), name


def test_every_finding_has_a_row_with_n_and_a_ci_or_a_reason():
    page = (ROOT / "docs" / "results.md").read_text()
    rows = [line for line in page.splitlines() if line.startswith("| seed") or line.startswith("| SPEC")]
    assert len(rows) == len(PAPER_FINDINGS.findings)
    for finding, row in zip(PAPER_FINDINGS.findings, rows):
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert finding.id in cells[1]
        verdict = cells[-1].split(" (our data: ")[0].strip("*")
        assert verdict in VERDICTS
        if verdict == NOT_RUN:
            assert cells[2].startswith("not run here: ")  # with the reason
        else:
            assert int(cells[3].split()[0]) > 0 and ("[" in cells[4] or " p " in cells[4] or "log-rank" in cells[4])
        if verdict == NOT_COMPARABLE:  # what the data say, and why not comparable, in one line
            assert "(our data: " in cells[-1]
            assert f"*Why not comparable:* {'; '.join(finding.differences())}." in page


def test_decision_rules_come_before_the_numbers():
    page = (ROOT / "docs" / "results.md").read_text()
    rules, summaries, table = (page.index("## Decision rules"), page.index("## How the numbers are summarised"),
                               page.index("## Findings"))
    assert rules < summaries < table
    assert "Wilson" in page[summaries:table] and "Kaplan-Meier" in page[summaries:table]
    assert "bootstrap interval" not in page  # retired: zero-width intervals on 0/5 or n = 3


def test_no_finding_about_evolved_controllers_is_credited_from_bbr_only_data(tmp_path):
    for finding in PAPER_FINDINGS.findings:
        if finding.evolved_claim and finding.fixed_data_only:
            m = finding.assess(Data(ROOT / "results"), tmp_path / f"{finding.id}.png")
            assert m.verdict in (NOT_COMPARABLE, NOT_RUN), finding.id

    def held(data, figure):
        return Measurement("ours", "3 + 3", "[1, 2]", HELD)

    bbr_only = Finding("x", "seed 004", "claim", "ref", (), held, evolved_claim=True, fixed_data_only=True)
    m = bbr_only.assess(None, tmp_path / "x.png")
    assert m.verdict == NOT_COMPARABLE and m.data_verdict == HELD and "BBR" in m.why_not_comparable
    other_budget = Finding("y", "seed 001", "claim", "ref", (), held, differs=("budget: a quarter",))
    assert other_budget.assess(None, tmp_path / "y.png").why_not_comparable == "budget: a quarter"
    same = Finding("z", "seed 001", "claim", "ref", (), held, evolved_claim=True)
    assert same.assess(None, tmp_path / "z.png").verdict == HELD  # evolved claim, evolved data, same conditions


def test_the_page_shows_the_registered_findings_and_the_harness_names_none(tmp_path, monkeypatch):
    """The harness holds no finding: the page measures what packages register (the papers'
    from baselines, through its entry point; here also one of a package of its own)."""
    assert PAPER_FINDINGS in registered_findings()
    harness = (ROOT / "robo_arena" / "bench" / "findings.py").read_text() + \
        (ROOT / "robo_arena" / "bench" / "results_page.py").read_text()
    assert "seed003" not in harness and "baselines.studies" not in harness and "rankga" not in harness

    def measure(data, figure):
        return Measurement("ours: 3 of 3", "3", "[1, 3]", HELD)

    mine = FindingSet((Finding("my-claim", "seed 009", "my claim", "the paper's figure", ("my-grid",), measure),),
                      {"my-grid": ("my command", "my scale")}, source="my_package/findings.py")
    monkeypatch.setitem(registry._FINDING_SETS, "my_package", mine)
    (tmp_path / "published" / "my-grid").mkdir(parents=True)
    page = render_results_page(tmp_path, tmp_path / "page" / "results.md")
    assert "edit baselines/findings.py or my_package/findings.py or add results" in page
    assert "| `my-grid/` | `my command` | my scale |" in page
    rows = [line for line in page.splitlines() if line.startswith(("| seed", "| SPEC"))]
    assert len(rows) == len(PAPER_FINDINGS.findings) + 1 and rows[-1].startswith("| seed 009 |")
    with pytest.raises(TypeError, match="FindingSet"):
        register_findings("broken", [mine])


def test_readme_headline_table_is_the_generated_one():
    readme = (ROOT / "README.md").read_text()
    assert readme_headline(readme) == headline_table(ROOT / "results")


def test_difference_interval_and_verdicts():
    rng = np.random.default_rng(0)
    low_cost, high_cost = rng.normal(10, 1, 10), rng.normal(20, 1, 10)
    diff, low, high = mean_difference(high_cost, low_cost)
    assert 9 < diff < 11 and low < diff < high and low > 0
    # Welch's interval by its formula: diff -/+ t(0.975, Welch-Satterthwaite df) * standard error
    va, vb = np.var(high_cost, ddof=1) / 10, np.var(low_cost, ddof=1) / 10
    df = (va + vb) ** 2 / (va ** 2 / 9 + vb ** 2 / 9)
    from scipy.stats import t

    half = t.ppf(0.975, df) * np.sqrt(va + vb)
    assert (low, high) == pytest.approx((diff - half, diff + half))
    assert directional_verdict(low, high) == HELD
    assert directional_verdict(-high, -low) == NOT_HELD
    assert directional_verdict(-1.0, 1.0) == INCONCLUSIVE
    assert directional_verdict(float("nan"), float("nan")) == INCONCLUSIVE
    assert equivalence_verdict(-0.1, 0.15) == HELD
    assert equivalence_verdict(0.3, 0.5) == NOT_HELD
    assert equivalence_verdict(-0.1, 0.5) == INCONCLUSIVE
    no_spread = mean_difference([1, 1, 1], [0, 0, 0])  # no spread: no interval, never a zero-width one
    assert no_spread[0] == 1.0 and np.isnan(no_spread[1]) and np.isnan(no_spread[2])
    assert np.isnan(mean_difference([1.0, 2.0, 3.0], [0.5, 1.5, 2.5], paired=True)[1])
    assert p_value_verdict(0.01, 0.99) == HELD and p_value_verdict(0.99, 0.01) == NOT_HELD
    assert p_value_verdict(0.03, 0.97) == INCONCLUSIVE


def _grid(tmp_path, method, costs, solved, scores=None, budget=1000):
    folder = tmp_path / "published" / "toy-v0"
    folder.mkdir(parents=True, exist_ok=True)
    for seed, (cost, ok) in enumerate(zip(costs, solved)):
        score = 0.0 if scores is None else scores[seed]
        append_result(folder / "results.jsonl", {
            "task": "toy-v0", "method": method, "seed": seed, "cost": cost, "solved": ok, "budget": budget,
            "target": 1.0, "cost_name": "episodes", "env_steps": 1, "agent_steps": 1, "wall_time": 0.0,
            "evaluations": [[1, 1, 1, score]], "curve": [[1, 1, 0.0]],
        })
    return Data(tmp_path)


def test_cost_claims_respect_censoring(tmp_path):
    data = _grid(tmp_path, "a", [10, 12, 11, 9, 10], [True] * 5)
    _grid(tmp_path, "b", [50, 55, 60, 52, 58], [True] * 5)
    assert compare_costs(data, "toy-v0", "a", "b", tmp_path / "f.png", "cost").verdict == HELD
    assert compare_costs(data, "toy-v0", "b", "a", tmp_path / "f.png", "cost").verdict == NOT_HELD
    # cheap only because it stopped short (censored below b's costs): its costs are lower bounds
    _grid(tmp_path, "c", [10, 12, 11, 9, 10], [False] * 5, budget=100)
    m = compare_costs(data, "toy-v0", "c", "b", tmp_path / "f.png", "cost")
    assert m.verdict == INCONCLUSIVE and any(line.startswith("Why not decided") for line in m.detail)
    assert "not reached (5 of 5 censored)" in m.ours and "median 55" in m.ours
    # a method that never got there, censored above the other's solved costs: the claim for it is refuted
    _grid(tmp_path, "d", [100, 120, 110, 90, 100], [False] * 5)
    m = compare_costs(data, "toy-v0", "d", "a", tmp_path / "f.png", "cost")
    assert m.verdict == NOT_HELD and "log-rank" in m.ci
    assert any("Fisher" in line and "0/5" in line for line in m.detail)
    # ... but it cannot be shown to cost more than another that never got there either
    assert compare_costs(data, "toy-v0", "c", "d", tmp_path / "f.png", "cost").verdict == INCONCLUSIVE
    assert (tmp_path / "f.png").stat().st_size > 0


def test_score_claims_and_missing_data(tmp_path):
    data = _grid(tmp_path, "a", [1] * 4, [False] * 4, scores=[0.5, 0.6, 0.55, 0.5])
    _grid(tmp_path, "b", [1] * 4, [False] * 4, scores=[0.5, 0.55, 0.6, 0.5])
    same = compare_scores(data, "toy-v0", "a", "b", tmp_path / "g.png", "score", equivalent=True)
    assert same.verdict == HELD
    assert compare_scores(data, "toy-v0", "a", "b", tmp_path / "g.png", "score").verdict == INCONCLUSIVE
    missing = compare_scores(data, "toy-v0", "a", "nobody", tmp_path / "g.png", "score")
    assert missing.verdict == NOT_RUN and "nobody" in missing.ours


def test_report_command_on_a_directory_of_grids_writes_the_page(tmp_path, capsys):
    _grid(tmp_path, "a", [10, 12], [True, True])
    page = tmp_path / "site" / "results.md"
    assert main(["report", str(tmp_path), "--page", str(page)]) == 0
    text = page.read_text()
    assert "| `toy-v0` | a | 2 | 2/2 [34%, 100%] | 10 episodes |" in text
    assert (tmp_path / "published" / "toy-v0" / "report.md").exists()
    empty = tmp_path / "nothing"
    empty.mkdir()
    assert main(["report", str(empty)]) == 2
    assert "no results.jsonl" in capsys.readouterr().err


@pytest.mark.parametrize("bad", [0, -1])
def test_predator_prey_study_rejects_bad_sizes(tmp_path, bad):
    from baselines.studies.predator_prey_arena import run_study

    with pytest.raises(ValueError, match="seeds"):
        run_study(tmp_path, seeds=bad, epochs=2)


def test_predator_prey_study_records_resume_and_repeat(tmp_path):
    from baselines.studies.predator_prey_arena import CONDITIONS, run_study

    first = run_study(tmp_path / "a", seeds=1, epochs=2)
    assert len(first) == len(CONDITIONS)
    assert len(run_study(tmp_path / "a", seeds=1, epochs=2)) == len(CONDITIONS)  # nothing replayed
    again = run_study(tmp_path / "b", seeds=1, epochs=2)

    def strip(records):
        return [{k: v for k, v in r.items() if k != "wall_time"} for r in records]

    assert strip(first) == strip(again)
    assert all(0.0 <= r["capture_rate"] <= 1.0 for r in first)
