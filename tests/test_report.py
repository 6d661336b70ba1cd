"""Report tables on hand-made missions, and the report CLI end to end."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from uavfire.report import tables
from uavfire.report.__main__ import main
from uavfire.results import ResultStore

BASE = {"days": 7.0, "fleet": {"method": "resolve", "size": 2}, "city": {"name": "small"}}


def manifest(h, planner, city="small", seed=0, **over):
    cfg = {**BASE, "planner": {"name": planner}, "seed": seed}
    for k, v in over.items():  # "planner.b" -> nested
        *path, leaf = k.split("__")
        d = cfg
        for p in path:
            d[p] = dict(d.get(p, {}))
            d = d[p]
        d[leaf] = v
    return {"config_hash": h, "city": city, "planner": planner, "config": cfg}


def missions(specs, fires=4, seeds=3):
    """Rows for ``specs = [(config_hash, planner, city, length_factor, time_factor)]``."""
    rows = []
    for h, planner, city, lf, tf in specs:
        for seed in range(seeds):
            for fire in range(fires):
                L = 100.0 + 10 * fire + seed
                rows.append({"config_hash": h, "city": city, "planner": planner, "seed": seed, "fire_id": fire,
                             "status": "ok", "time_s": 50.0, "smoothed_length_m": L * lf,
                             "smoothed_arrival_s": 50.0 + tf * L / 10, "converge_iter": 100,
                             "pitch_violations": 0})
    return pd.DataFrame(rows)


FOUR = [("A", "astar", "small", 1.0, 1.0), ("I", "improved_astar", "small", 1.02, 0.95),
        ("R", "rrt_star", "small", 1.3, 1.4), ("P", "apf", "small", 1.5, 1.6)]


def report_tables(specs, drop=()):
    m = missions(specs)
    m = m[~m["planner"].isin(drop)]
    man = [manifest(h, p, c) for h, p, c, _, _ in specs if p not in drop]
    groups = tables.config_groups(man)
    a = tables.annotate(m, groups)
    return a, tables.table2(a).set_index("label"), tables.paired_comparison(a).set_index("label")


def test_table2_is_relative_to_exact_astar_on_the_same_fire():
    a, t2, paired = report_tables(FOUR)
    assert t2.loc["astar", "length_ratio"] == pytest.approx(1.0) and t2.loc["astar", "total_cost"] == 1.0
    assert t2.loc["improved_astar", "length_ratio"] == pytest.approx(1.02)
    assert t2.loc["improved_astar", "time_ratio"] == pytest.approx(0.95)
    assert t2.loc["improved_astar", "total_cost"] == pytest.approx(0.5 * 1.02 + 0.5 * 0.95)
    assert t2.loc["rrt_star", "c1_m_lo"] <= t2.loc["rrt_star", "c1_m"] <= t2.loc["rrt_star", "c1_m_hi"]
    assert (t2["fires_without_exact"] == 0).all() and (t2["ok"] == 12).all()
    # raw C1 in metres, C2 in seconds from the fire's report
    assert t2.loc["astar", "c1_m"] == pytest.approx(a[a.planner == "astar"]["smoothed_length_m"].mean())
    assert t2.loc["astar", "c2_s"] == pytest.approx((a[a.planner == "astar"]["smoothed_length_m"] / 10).mean())
    assert paired.loc["rrt_star", "pairs"] == 12 and paired.loc["rrt_star", "c1_diff_m"] > 0
    assert paired.loc["rrt_star", "c1_wilcoxon_p"] < 0.01 and paired.loc["improved_astar", "c2_diff_s"] < 0


def test_adding_or_removing_planners_never_changes_another_planners_numbers():
    _, four, p4 = report_tables(FOUR)
    _, two, p2 = report_tables(FOUR, drop=("rrt_star", "apf"))
    assert set(two.index) == {"astar", "improved_astar"}
    cols = [c for c in tables.TABLE2_COLUMNS if c not in ("group", "city", "label", "planner", "config_hash")]
    pd.testing.assert_frame_equal(four.loc[list(two.index), cols], two[cols])
    pd.testing.assert_frame_equal(p4.loc[["improved_astar"]], p2.loc[["improved_astar"]])


def test_failures_are_counted_and_fires_without_exact_astar_have_nan_ratios():
    m = missions(FOUR[:2])
    lost = (m.planner == "astar") & (m.seed == 0) & (m.fire_id < 2)
    m.loc[lost, "status"] = "timeout"
    m.loc[(m.planner == "improved_astar") & (m.fire_id == 3), "status"] = "constraint_violation"
    groups = tables.config_groups([manifest("A", "astar"), manifest("I", "improved_astar")])
    a = tables.annotate(m, groups)
    t2 = tables.table2(a).set_index("label")
    assert t2.loc["improved_astar", "ok"] == 9 and t2.loc["improved_astar", "fires_without_exact"] == 2
    assert t2.loc["improved_astar", "length_ratio"] == pytest.approx(1.02)  # the NaN ratios are left out
    fires = tables.fires_per_city(a, pd.DataFrame({"group_label": ["small"] * 4, "seed": [0, 1, 2, 3]}))
    assert fires.loc["small", "mean"] == 3.0 and fires.loc["small", "min"] == 0  # seed 3 saw no fire
    s = tables.status_counts(a).set_index("label")
    assert s.loc["improved_astar", "constraint_violation"] == 3 and s.loc["astar", "timeout"] == 2
    assert s.loc["astar", "missions"] == 12


def test_unlike_runs_are_never_pooled():
    """Different days / fleet methods are separate groups; planner keys label the configs."""
    specs = [("A1", "astar", "small", 1.0, 1.0), ("W0", "improved_astar", "small", 1.0, 1.0),
             ("W1", "improved_astar", "small", 1.1, 0.9), ("A7", "astar", "small", 1.0, 1.0),
             ("S7", "improved_astar", "small", 1.2, 1.2)]
    man = [manifest("A1", "astar", days=1.0), manifest("W0", "improved_astar", days=1.0, planner__b=0.0),
           manifest("W1", "improved_astar", days=1.0, planner__b=0.5), manifest("A7", "astar"),
           manifest("S7", "improved_astar", planner__b=0.0, fleet__method="sipp")]
    groups = tables.config_groups(man)
    assert groups["group"].nunique() == 3
    labels = dict(zip(groups["config_hash"], groups["label"]))
    assert labels["W0"] == "improved_astar b=0" and labels["W1"] == "improved_astar b=0.5"
    glabel = dict(zip(groups["config_hash"], groups["group_label"]))
    assert glabel["A1"] == glabel["W1"] != glabel["A7"] != glabel["S7"]
    assert "days=1" in glabel["A1"] and "fleet.method=sipp" in glabel["S7"]
    a = tables.annotate(missions(specs), groups)
    t2 = tables.table2(a).set_index("config_hash")
    assert t2.loc["W1", "length_ratio"] == pytest.approx(1.1)  # against A1 (same days), not A7
    assert np.isnan(t2.loc["S7", "length_ratio"]) and t2.loc["S7", "fires_without_exact"] == 12  # no A* with sipp
    gt = tables.groups_table(groups, a)
    assert len(gt) == 3 and (gt.set_index("group").loc[glabel["S7"], "exact_astar"] == False)  # noqa: E712
    p = tables.paired_comparison(a)
    assert set(p["label"]) == {"improved_astar b=0", "improved_astar b=0.5"} and (p["pairs"] == 12).all()


@pytest.mark.parametrize("experiment", ["paper", "smoke", "weights", "weights_reference"])
def test_each_experiment_has_its_own_directory(experiment):
    from uavfire.config import compose

    want = "results/weights" if experiment.startswith("weights") else f"results/{experiment}"
    assert compose([f"experiment={experiment}"]).out == want
    assert compose([f"experiment={experiment}", "out=/elsewhere"]).out == "/elsewhere"


def test_normalisation_weights():
    with pytest.raises(ValueError, match="both 0"):
        tables.Normalisation(0.0, 0.0)
    with pytest.raises(ValueError, match="--w-time=-1"):
        tables.Normalisation(1.0, -1.0)


def run_map(tmp_path, movingai_dir, *extra):
    from uavfire.config import compose, resolve
    from uavfire.experiment import run_experiment

    cfg = compose([f"map={movingai_dir / 'arena.map'}", "fleet.size=1", "reps=2", "missions=6", f"out={tmp_path}",
                   *extra])
    run_experiment(resolve(cfg), OmegaConf.to_container(cfg, resolve=True), ResultStore(tmp_path))


def test_report_cli_on_a_real_run(tmp_path, movingai_dir, capsys):
    run_map(tmp_path, movingai_dir)
    run_map(tmp_path, movingai_dir, "planner=improved_astar")
    run_map(tmp_path, movingai_dir, "planner=improved_astar", "planner.b=0.5")
    assert main([str(tmp_path)]) == 0
    rep = tmp_path / "report"
    for name in ("report.md", "table2_total_cost.csv", "groups.csv", "status_counts.csv", "fig4_fires.png",
                 "fig5_convergence.png", "fig6_total_cost.png", "paired.csv"):
        assert (rep / name).is_file(), name
    t2 = pd.read_csv(rep / "table2_total_cost.csv").set_index("label")
    assert set(t2.index) == {"astar", "improved_astar b=0", "improved_astar b=0.5"}
    assert t2.loc["astar", "length_ratio"] == pytest.approx(1.0) and (t2["ok"] == 12).all()
    assert t2["length_ratio"].notna().all() and (t2["fires_without_exact"] == 0).all()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".report-")]
    # what each run cost: its own peak resident memory, in the manifest and the report
    manifests = ResultStore(tmp_path).runs()
    assert all(m["peak_rss_scope"] == "run" and 10 < m["peak_rss_mb"] < 4096 for m in manifests)
    res = pd.read_csv(rep / "resources.csv").set_index("label")
    assert set(res.index) == set(t2.index) and (res["runs"] == 2).all()
    assert (res["start_rss_mb_median"] > 10).all() and (res["start_rss_mb_median"] <= res["peak_rss_mb_median"] + 2.0).all()


def test_report_cli_bad_input(tmp_path, capsys):
    assert main([str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert main([str(tmp_path)]) == 2
    assert "no complete runs" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    assert main([str(tmp_path), "--w-length", "0", "--w-time", "0"]) == 2


def test_a_report_over_zero_missions_says_so(tmp_path, capsys):
    from uavfire import schema

    store = ResultStore(tmp_path)  # as a city run whose period saw no fire writes it
    for seed in (0, 1):
        store.write_run(f"r{seed}", {"seed": seed, "planner": {"name": "astar"}}, "small", "astar",
                        {t: schema.frame(t, []) for t in schema.RUN_TABLES})
    assert main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "2 intact run(s) hold 0 missions" in err and "nothing to report" in err
    assert not (tmp_path / "report").exists()


def test_a_damaged_run_is_named_and_left_out(tmp_path, movingai_dir, capsys):
    run_map(tmp_path, movingai_dir)
    store = ResultStore(tmp_path)
    victim = store.runs()[0]
    f = tmp_path / victim["files"]["legs"]
    f.write_bytes(f.read_bytes()[:100])  # truncated
    assert main([str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert f"run {victim['run_id']}: {victim['files']['legs']}" in err and "truncated" in err
    md = (tmp_path / "report" / "report.md").read_text()
    assert "damaged runs: 1" in md and victim["run_id"] in md
    assert json.loads((tmp_path / "_runs" / f"{victim['run_id']}.json").read_text())  # left for bench to heal


def test_fig4_counts_fires_per_repetition_by_class(tmp_path):
    from uavfire.report import figures

    specs = [("A", "astar", "small", 1.0, 1.0), ("I", "improved_astar", "small", 1.02, 0.95)]
    m = missions(specs, fires=4, seeds=3)
    # fires 0 and 1 are towers, 2 and 3 houses; the same fires for both planners
    m["fire_class"] = np.where(m["fire_id"] < 2, "commercial_highrise", "dense_residential")
    m.loc[(m["seed"] == 2) & (m["fire_id"] == 3), "fire_class"] = "commercial_highrise"
    groups = tables.config_groups([manifest(h, p, c, seed=s) for h, p, c, _, _ in specs for s in range(4)])
    a = tables.annotate(m, groups)
    f = tables.fires_per_city(a, tables.run_seeds([manifest(h, p, c, seed=s) for h, p, c, _, _ in specs
                                                   for s in range(4)], groups))
    assert f.loc["small", "count"] == 4 and f.loc["small", "mean"] == 3.0  # seed 3: no fire
    assert f.loc["small", "mean_commercial_highrise"] == pytest.approx(7 / 4)
    assert f.loc["small", "mean_dense_residential"] == pytest.approx(5 / 4)
    assert list(f.columns[-2:]) == ["mean_commercial_highrise", "mean_dense_residential"]
    assert figures.fig4_fires(f, tmp_path / "fig4.png").is_file()
    # rows without a class (a MovingAI map, older results) are counted apart, never dropped
    f = tables.fires_per_city(tables.annotate(missions(specs), groups))
    assert f.loc["small", "mean_unclassified"] == pytest.approx(4.0)


def test_airspace_table_means_per_mission_and_method():
    specs = [("A", "astar", "small", 1.0, 1.0)]
    m = missions(specs, fires=4, seeds=1).assign(run_id="r", fleet_method="resolve", conflicts=[0, 2, 1, 3],
                                                 waits=[0, 1, 1, 2], wait_s=[0.0, 4.0, 2.0, 6.0],
                                                 altitude_shifts=[0, 1, 0, 1], dispatch_wait_s=[0.0, 0.0, 30.0, 10.0],
                                                 separation_violations=0)
    m.loc[3, "status"] = "infeasible"  # a failed mission still counts what it resolved
    a = tables.annotate(m, tables.config_groups([manifest("A", "astar")]))
    legs = pd.DataFrame({"run_id": "r", "fire_id": [0, 1, 2, 3], "status": "ok", "takeoff_s": [0.0, 50.0, 500.0, 900.0],
                         "back_s": [100.0, 150.0, 600.0, 950.0]})
    t = tables.airspace_table(a, legs).iloc[0]
    assert (t["missions"], t["ok"], t["fleet_method"]) == (4, 3, "resolve")
    assert t["conflicts"] == 1.5 and t["waits"] == 1.0 and t["wait_s"] == 3.0 and t["altitude_shifts"] == 0.5
    assert t["dispatch_wait_s"] == 10.0 and t["separation_violations"] == 0
    assert t["overlapping"] == 0.5  # fires 0 and 1 are in the air together; 2 and 3 alone
    assert np.isnan(tables.airspace_table(a).iloc[0]["overlapping"])


def test_figures_drawn_in_a_second_process_are_the_same_files(tmp_path, movingai_dir, monkeypatch):
    """A large results directory has its figures drawn in a worker process beside the tables
    (uavfire.report.PARALLEL_MIN_RUNS): every file of the report is byte-for-byte the one the
    single process writes (the PDFs' dates fixed by SOURCE_DATE_EPOCH)."""
    import uavfire.report as report

    run_map(tmp_path, movingai_dir)
    run_map(tmp_path, movingai_dir, "planner=improved_astar")
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1766620800")
    files, where = {}, {}
    result = report._Job.result

    def spied(job):  # where each figure job was drawn: in the worker if its future held the value
        value = result(job)
        where[name].append(job.future is not None)
        return value

    monkeypatch.setattr(report._Job, "result", spied)
    for name, threshold in (("serial", 10**9), ("parallel", 1)):
        monkeypatch.setattr(report, "PARALLEL_MIN_RUNS", threshold)
        where[name] = []
        rep = report.make_report(tmp_path, parallel=True)
        files[name] = {p.name: p.read_bytes() for p in rep.iterdir()}
    assert files["serial"].keys() == files["parallel"].keys() and "fig6_total_cost.pdf" in files["serial"]
    assert [n for n in files["serial"] if files["serial"][n] != files["parallel"][n]] == []
    # the comparison means something only if the worker drew them (no silent fallback to this process)
    assert where["serial"] and not any(where["serial"])
    assert len(where["parallel"]) == len(where["serial"]) and all(where["parallel"]), where
    drawer = report._Drawer(parallel=True)
    try:
        assert drawer._pool is not None and drawer.submit(report.figures.display_name, "astar").result() == "Exact A*"
    finally:
        drawer.close()
