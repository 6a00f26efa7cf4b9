"""The ablation table of ga-seed003-paper: per-seed costs, censoring, Wilson intervals and the
one-sided tests against the paper's preset, from records."""

import pytest

from baselines.studies.kth_ablations import ablation_rows


def _record(method, seed, cost, solved, task="race-clean-laps-v1"):
    return {"task": task, "method": method, "seed": seed, "cost": cost, "solved": solved}


def test_rows_compare_each_variant_with_the_paper_preset_and_mark_censored_runs():
    records = [_record("ga-seed003-paper", s, c, ok) for s, (c, ok) in enumerate([(30, True)] + [(20000, False)] * 4)]
    records += [_record("ga-seed003-paper+elite", s, c, True) for s, c in enumerate([15, 40, 25, 60, 10])]
    records += [_record("cmaes", 0, 20000, False), _record("ga-seed003-paper", 9, 5, True, task="race-clean-laps-v0")]
    header, rule, paper, elite = ablation_rows(records)
    assert header.count("|") == rule.count("|")
    assert paper.startswith("| `ga-seed003-paper` | 5 | 30, 20,000 c, 20,000 c, 20,000 c, 20,000 c | 1/5 [")
    assert paper.endswith("| not reached |  |  |")  # more than half censored; no test against itself
    cells = [cell.strip() for cell in elite.split("|")[1:-1]]
    assert cells[:5] == ["`ga-seed003-paper+elite`", "5", "15, 40, 25, 60, 10", "5/5 [0.57, 1.00]", "25"]
    assert float(cells[5]) == pytest.approx(6 / 252, abs=1e-3)  # Fisher: P(all 6 solved runs in 5/5 vs 1/5)
    assert float(cells[6]) < 0.05  # the log-rank test finds the elite variant cheaper


def test_without_the_paper_preset_there_is_nothing_to_compare_against():
    with pytest.raises(ValueError, match="no ga-seed003-paper runs"):
        ablation_rows([_record("ga-seed003-paper+elite", 0, 10, True)])
