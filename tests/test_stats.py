"""Censoring-aware statistics of the learning cost: Kaplan-Meier, RMST, Wilson, and the report's cells."""

import math

import pytest

from robo_arena.bench.grid import append_result, load_results
from robo_arena.bench.report import write_report
from robo_arena.bench.results_page import headline_table
from robo_arena.bench.stats import (
    compare_success,
    compare_survival,
    iqm,
    kaplan_meier,
    km_median,
    pairwise_tests,
    probability_of_improvement,
    restricted_mean,
    summarise,
    wilson_interval,
)


def test_kaplan_meier_median_and_restricted_mean_by_hand():
    # costs 2, 3+, 5, 5, 8+, 10 (+: censored). Product-limit estimate of "still unsolved":
    #   after 2: 6 at risk, 1 solved -> 5/6
    #   3+ leaves the risk set (4 at risk at 5)
    #   after 5: 2 of 4 solved -> 5/6 * 2/4 = 5/12  (first value <= 1/2: the median is 5)
    #   8+ leaves (1 at risk at 10); after 10: 1 of 1 -> 0
    # RMST to 10 = 2 * 1 + (5 - 2) * 5/6 + (10 - 5) * 5/12
    curve = kaplan_meier([2, 3, 5, 5, 8, 10], [True, False, True, True, False, True])
    assert curve.at(1.9) == 1.0
    assert curve.at(2) == pytest.approx(5 / 6)
    assert curve.at(7) == pytest.approx(5 / 12)
    assert curve.at(10) == pytest.approx(0.0)
    assert km_median(curve) == 5
    assert restricted_mean(curve, 10) == pytest.approx(2 + 3 * 5 / 6 + 5 * 5 / 12)
    assert restricted_mean(curve, 4) == pytest.approx(2 + 2 * 5 / 6)  # a shorter horizon cuts the area


def test_median_not_reached_when_too_many_runs_are_censored():
    # 4+, 4+, 6, 9+, 9+: after 6, 1 of 3 at risk solved -> 2/3 still unsolved: never <= 1/2
    curve = kaplan_meier([4, 4, 6, 9, 9], [False, False, True, False, False])
    assert km_median(curve) is None
    assert restricted_mean(curve, 9) == pytest.approx(6 * 1 + 3 * 2 / 3)


def test_uncensored_restricted_mean_is_the_plain_mean():
    costs = [3.0, 7.0, 7.0, 11.0]
    curve = kaplan_meier(costs, [True] * 4)
    assert restricted_mean(curve, max(costs)) == pytest.approx(sum(costs) / 4)
    assert km_median(curve) == 7.0


def test_wilson_interval_against_the_formula():
    k, n, z = 3, 10, 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    low, high = wilson_interval(k, n)
    assert low == pytest.approx(centre - half, abs=1e-9) and high == pytest.approx(centre + half, abs=1e-9)
    assert low == pytest.approx(0.1078, abs=1e-4) and high == pytest.approx(0.6032, abs=1e-4)
    none_low, none_high = wilson_interval(0, 5)
    assert none_low == 0.0 and none_high > 0.4  # 0/5 is not a point at 0


def test_method_comparisons():
    more, less = compare_success(9, 10, 0, 5)
    assert more < 0.01 and less > 0.9
    cheap, dear = compare_survival([10, 12, 11, 9], [True] * 4, [50, 60, 55, 52], [True] * 4)
    assert cheap < 0.025 < dear
    # never solved, censored at a low count: cannot be called cheaper than runs solved later
    assert compare_survival([10, 12, 11], [False] * 3, [50, 60, 55], [True] * 3) is None
    cheap, dear = compare_survival([10, 12, 70], [False] * 3, [50, 60, 55], [True] * 3)
    assert cheap > 0.025 and dear > 0.025  # one censored run still at risk: too little to decide
    assert compare_survival([1, 2], [False, False], [3, 4], [False, False]) is None
    assert iqm([0, 1, 2, 3, 4, 100, 5, 6]) == pytest.approx(3.5)  # the middle half: 2, 3, 4, 5
    # pairs (2, 1) win, (2, 3) loss, (3, 1) win, (3, 3) tie counted half
    assert probability_of_improvement([2, 3], [1, 3]) == pytest.approx((1 + 0 + 1 + 0.5) / 4)


def _grid(folder, method, costs, solved, budget=1000):
    folder.mkdir(parents=True, exist_ok=True)
    for seed, (cost, ok) in enumerate(zip(costs, solved)):
        append_result(folder / "results.jsonl", {
            "task": "toy-v0", "method": method, "seed": seed, "cost": cost, "solved": ok, "budget": budget,
            "target": 1.0, "cost_name": "episodes", "env_steps": 7, "agent_steps": 7, "wall_time": 0.0,
            "evaluations": [], "curve": [[1, 1, 0.0]],
        })


def _row(report: str, method: str) -> list[str]:
    line = next(line for line in report.splitlines() if line.startswith(f"| {method} |"))
    return [cell.strip() for cell in line.strip("|").split("|")]


def test_all_censored_cell_renders_not_reached_never_a_mean(tmp_path):
    folder = tmp_path / "published" / "toy-v0"
    _grid(folder, "stuck", [300, 300, 300], [False] * 3)
    row = _row(write_report(folder).read_text(), "stuck")
    assert row[2].startswith("0/3 [0.00, ") and row[3] == "3"
    assert row[4] == "not reached (3 of 3 censored)"
    assert "300" not in " ".join(row[4:6])  # neither the KM median nor the RMST shows a cost
    headline = next(line for line in headline_table(tmp_path).splitlines() if "| stuck |" in line)
    assert "not reached (3 censored)" in headline and "300" not in headline


def test_mixed_cell_never_shows_the_plain_mean_of_solved_and_censored(tmp_path):
    folder = tmp_path / "published" / "toy-v0"
    _grid(folder, "mixed", [10, 20, 100, 200], [True, True, False, False])
    summary = summarise(load_results(folder))[0]
    # still unsolved: after 10 -> 3/4, after 20 -> 2/4 (the median); 100+ and 200+ censored
    assert summary.km_median == 20 and summary.censored == 2
    assert summary.rmst == pytest.approx(10 * 1 + 10 * 3 / 4 + 180 * 2 / 4)
    report = write_report(folder).read_text()
    row = _row(report, "mixed")
    assert row[4] == "20.0" and row[5] == "108 (200)"
    plain_mean = (10 + 20 + 100 + 200) / 4
    assert f"{plain_mean:.1f}" not in report and f"{plain_mean:,.0f}" not in " ".join(row)


def test_survival_figure_is_written_and_shown(tmp_path):
    folder = tmp_path / "published" / "toy-v0"
    _grid(folder, "a", [10, 20, 100], [True, True, False])
    _grid(folder, "b", [5, 6, 7], [True, True, True])
    report = write_report(folder).read_text()
    image = folder / "survival_toy-v0.png"
    assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and image.stat().st_size > 5000
    assert "(survival_toy-v0.png)" in report


def test_pairwise_tests_skip_pairs_without_any_solved_run(tmp_path):
    folder = tmp_path / "published" / "toy-v0"
    _grid(folder, "solver", [5, 6, 7, 8, 9], [True] * 5)
    _grid(folder, "stuck", [50] * 5, [False] * 5)
    _grid(folder, "stuck-too", [40] * 5, [False] * 5)
    pairs = pairwise_tests(summarise(load_results(folder)))
    assert [(a, b) for a, b, _, _ in pairs] == [("solver", "stuck"), ("solver", "stuck-too")]
    # 5/5 against 0/5: the observed table has hypergeometric probability 1 / C(10, 5); two-sided doubles it
    assert pairs[0][2] == pytest.approx(2 / math.comb(10, 5))
    assert pairs[0][3] < 0.01
    assert "| solver vs stuck |" in write_report(folder).read_text()
