"""The race-clean-laps-v1 studies: random networks' lap rate, and the grid beside Table 4.2."""

from __future__ import annotations

import json

from baselines.studies import kth_paper_comparison, kth_random_networks


def test_lap_rate_races_the_networks_it_is_asked_for():
    row = kth_random_networks.lap_rate(10, max_speed=15.0, laps=1, seed=0)
    assert row["networks"] == 10 and 0 <= row["lapped"] <= row["first_lap"] <= 10
    assert row["ci"][0] <= row["rate"] <= row["ci"][1]


def test_the_comparison_counts_runs_inside_table_4_2s_range_of_their_own_column(tmp_path, capsys):
    assert kth_paper_comparison.inside_table_range(819) and kth_paper_comparison.inside_table_range(6559)
    assert not kth_paper_comparison.inside_table_range(33) and not kth_paper_comparison.inside_table_range(7000)
    assert kth_paper_comparison.inside_table_range(7000, cars=5) and not kth_paper_comparison.inside_table_range(900, cars=5)
    runs = {"ga-seed003-paper": [(True, 33), (True, 900), (False, 20_000)],
            "ga-seed003-paper-c5": [(True, 900), (True, 7000), (False, 20_000)], "bbr": [(True, 0)]}
    records = [dict(task="race-clean-laps-v1", method=method, seed=seed, solved=solved, cost=cost,
                    budget=40_000_000, env_steps=1, agent_steps=1, wall_time=1.0, curve=[])
               for method, rows in runs.items() for seed, (solved, cost) in enumerate(rows)]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    assert kth_paper_comparison.main([str(tmp_path), str(tmp_path / "costs.png")]) == 0
    out = capsys.readouterr().out
    assert "ga-seed003-paper: 3 runs, 2 solved, 1 inside 819-6,559 (Table 4.2, 10 cars a generation)" in out
    assert "ga-seed003-paper-c5: 3 runs, 2 solved, 1 inside 2,164-18,712 (Table 4.2, 5 cars a generation)" in out
    assert "bbr" not in out  # a fixed reference (cost 0 on the log axis) learns nothing to compare
    assert (tmp_path / "costs.png").stat().st_size > 0
