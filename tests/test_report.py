"""Report tables on hand-made missions, and the report CLI end to end."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from uavfire.report import tables
from uavfire.report.__main__ import main


def missions(rows):
    cols = ["city", "planner", "seed", "fire_id", "status", "length_m", "time_s", "arrival_s", "iterations",
            "converge_iter"]
    return pd.DataFrame(rows, columns=cols)


@pytest.fixture
def two_planners():
    rows = []
    for seed in range(3):
        for fire in range(4):
            L = 100.0 + 10 * fire
            rows.append(["small", "astar", seed, fire, "ok", L, 50.0, 50.0 + L / 10, 400, 400])
            rows.append(["small", "improved_astar", seed, fire, "ok", L * 1.02, 50.0, 50.0 + L / 10, 100, 100])
    rows.append(["small", "apf", 0, 0, "unreachable", np.nan, 50.0, np.nan, 9, 9])
    return missions(rows)


def test_total_cost_normalises_per_city_on_a_common_scale(two_planners):
    m = tables.with_total_cost(two_planners)
    ok = m[m.status == "ok"]
    # the common scale is the mean over all ok missions of the city, every planner included
    assert ok["c1_norm"].mean() == pytest.approx(1.0) and ok["c2_norm"].mean() == pytest.approx(1.0)
    assert np.isnan(m[m.status != "ok"]["total_cost"]).all()
    t2 = tables.table2(m)
    assert t2.loc["improved_astar", "small"] > t2.loc["astar", "small"]  # longer paths, same times
    w = tables.with_total_cost(two_planners, tables.Normalisation(w_length=0.0, w_time=1.0))
    t2w = tables.table2(w)
    assert t2w.loc["improved_astar", "small"] == pytest.approx(t2w.loc["astar", "small"])
    with pytest.raises(ValueError, match="both 0"):
        tables.Normalisation(0.0, 0.0)
    with pytest.raises(ValueError, match="--w-time=-1"):
        tables.Normalisation(1.0, -1.0)


def test_success_and_status_tables_count_failures(two_planners):
    m = tables.with_total_cost(two_planners)
    s = tables.success_table(m)
    assert s.loc["apf", "small"] == 0.0 and s.loc["astar", "small"] == 1.0
    counts = tables.status_counts(m)
    assert int(counts[counts.planner == "apf"]["unreachable"].iloc[0]) == 1


def test_paired_comparison_and_gap(two_planners):
    m = tables.with_total_cost(two_planners)
    p = tables.paired_comparison(m, reference="improved_astar").set_index("planner")
    assert p.loc["astar", "pairs"] == 12
    assert p.loc["astar", "mean_diff"] < 0  # exact A* is shorter here
    assert p.loc["astar", "ci_low"] <= p.loc["astar", "mean_diff"] <= p.loc["astar", "ci_high"]
    assert p.loc["astar", "wilcoxon_p"] < 0.01
    assert p.loc["apf", "pairs"] == 0 and np.isnan(p.loc["apf", "wilcoxon_p"])
    gap = tables.optimality_gap(m).set_index("city")
    assert gap.loc["small", "length_gap_mean"] == pytest.approx(0.02)
    assert gap.loc["small", "time_gap_mean"] == pytest.approx(0.0)
    assert gap.loc["small", "expansion_ratio"] == pytest.approx(4.0)
    fires = tables.fires_per_city(m)
    assert fires.loc["small", "mean"] == 4


def test_report_cli_on_a_real_run(tmp_path, movingai_dir):
    from uavfire.config import compose, resolve
    from uavfire.experiment import run_experiment
    from uavfire.results import ResultStore
    from omegaconf import OmegaConf

    cfg = compose([f"map={movingai_dir / 'arena.map'}", "fleet.size=1", "reps=2", "missions=10", f"out={tmp_path}"])
    run_experiment(resolve(cfg), OmegaConf.to_container(cfg, resolve=True), ResultStore(tmp_path))
    assert main([str(tmp_path)]) == 0
    rep = tmp_path / "report"
    for name in ("report.md", "table2_total_cost.csv", "fig4_fires.png", "fig5_convergence.png",
                 "fig6_total_cost.png", "paired.csv"):
        assert (rep / name).is_file(), name
    t2 = pd.read_csv(rep / "table2_total_cost.csv")
    assert list(t2.columns) == ["planner", "map-arena"] and t2["map-arena"].iloc[0] == pytest.approx(1.0)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".report-")]


def test_report_cli_bad_input(tmp_path, capsys):
    assert main([str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert main([str(tmp_path)]) == 2
    assert "no complete runs" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    assert main([str(tmp_path), "--w-length", "0", "--w-time", "0"]) == 2
