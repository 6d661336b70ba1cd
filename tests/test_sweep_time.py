"""The sweep's time summary (uavfire.bench.sweep_time_summary) and the runs' stage timings
(the manifest's ``timings_s``, docs/results.md), on a tiny multirun."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from uavfire.bench import STAGES, sweep_time_summary
from uavfire.results import ResultStore


def test_tiny_multirun_prints_where_the_time_went(tmp_path):
    out = tmp_path / "res"
    p = subprocess.run([sys.executable, "-m", "uavfire.bench", "--multirun", "experiment=smoke",
                        "planner=astar,improved_astar", "seed=0", "days=1", f"out={out}"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    text = p.stdout + p.stderr
    assert "sweep time by planner and stage" in text
    lines = {ln.split()[0]: ln.split() for ln in text.splitlines() if ln.split() and ln.split()[0] in
             ("astar", "improved_astar", "all")}
    assert set(lines) == {"astar", "improved_astar", "all"}
    assert lines["all"][1] == "2" and lines["astar"][1] == "1"
    store = ResultStore(out)
    legs = store.load("legs")
    cold = []
    for man in store.runs():
        run_id, t = man["run_id"], man["timings_s"]
        assert set(STAGES) <= set(t) and all(t[k] >= 0 for k in STAGES)
        mine = legs[legs["run_id"] == run_id]
        assert t["planning_s"] == pytest.approx(float(np.nansum(mine["plan_runtime_s"])), abs=1e-3)
        assert t["deconfliction_s"] == pytest.approx(float(np.nansum(mine["deconflict_runtime_s"])), abs=1e-3)
        assert t["warmup_s"] > 0  # each planner config warms up once in the process
        if "startup_s" in t:
            assert t["first_plan_s"] > 0 and t["startup_s"] <= t["first_plan_s"]
            cold.append(man["planner"])
        else:
            assert "first_plan_s" not in t
    # the basic launcher runs both jobs in one process: only its first run is a cold start
    assert cold == ["astar"]
    # the "all" row sums the planners' totals
    assert float(lines["all"][-2]) == pytest.approx(float(lines["astar"][-2]) + float(lines["improved_astar"][-2]),
                                                    abs=0.15)


def test_summary_skips_runs_without_timings_and_sums_the_rest(tmp_path):
    store = ResultStore(tmp_path / "res")
    store.manifest_path("a").parent.mkdir(parents=True)
    store.manifest_path("a").write_text(json.dumps({"planner": "apf", "timings_s": dict.fromkeys(STAGES, 1.0)}))
    store.manifest_path("b").write_text(json.dumps({"planner": "apf", "timings_s": {"planning_s": 3.0}}))
    store.manifest_path("c").write_text(json.dumps({"planner": "apf"}))  # an older manifest: no timings
    sweep = tmp_path / "sweep"
    (sweep / "_timings").mkdir(parents=True)
    runs = [{"out": str(tmp_path / "res"), "run_id": r} for r in ("a", "b", "c", "missing")]
    (sweep / "_timings" / "0.json").write_text(json.dumps({"job": 0, "runs": runs}))
    text = sweep_time_summary(sweep)
    row = next(ln.split() for ln in text.splitlines() if ln.startswith("apf"))
    assert row[1] == "2"  # a and b; c has no timings, "missing" no manifest
    assert float(row[-2]) == pytest.approx(len(STAGES) + 3.0)
    assert sweep_time_summary(tmp_path / "nothing") == ""
