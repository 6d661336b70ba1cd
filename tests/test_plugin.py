"""Plug-in planners: a class outside uavfire runs in the experiments and the report by config alone."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from uavfire.config import compose, resolve
from uavfire.errors import ConfigError
from uavfire.planners import PluginConfig
from uavfire.results import ResultStore

TESTS = Path(__file__).resolve().parent
CONF = TESTS / "plugin_conf"
TARGET = "planner._target_=plugin_planner.RangeLimitedPlanner"
RUN = ["city=small", "days=1.0", "reps=1", "fleet.size=1"]


def bench(*args, cwd, pythonpath=(TESTS,)):
    path = [*map(str, pythonpath), *filter(None, [os.environ.get("PYTHONPATH")])]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    return subprocess.run([sys.executable, "-m", "uavfire.bench", *args], capture_output=True, text=True, cwd=cwd,
                          env=env)


def files(path):
    return sorted(p for p in path.rglob("*") if p.is_file()) if path.exists() else []


def test_a_plugin_runs_beside_a_uavfire_planner_and_in_the_report(tmp_path):
    """A sweep over a uavfire planner and a plug-in with its own config file (hydra.searchpath)."""
    out = tmp_path / "res"
    p = bench("--multirun", *RUN, "planner=astar,range_limited", f"hydra.searchpath=[file://{CONF}]",
              f"out={out}", cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    m = ResultStore(out).load("missions")
    assert set(m["planner"]) == {"astar", "range_limited"}
    a, b = (m[m.planner == k].set_index("fire_id").sort_index() for k in ("astar", "range_limited"))
    assert len(a) >= 1 and (b["status"] == "ok").all()
    # it flies exact A*'s paths: the same lengths on the same fires
    assert a.index.equals(b.index) and (abs(a["length_m"] - b["length_m"]) < 1e-9).all()
    # its parameters are in the run's config (and so in its run id)
    runs = {r["planner"]: r["config"]["planner"] for r in ResultStore(out).runs()}
    assert runs["range_limited"]["max_range_m"] == 5000.0
    r = subprocess.run([sys.executable, "-m", "uavfire.report", str(out)], capture_output=True, text=True,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr[-3000:]
    t2 = pd.read_csv(out / "report" / "table2_total_cost.csv").set_index("label")
    assert "range_limited" in t2.index and t2.loc["range_limited", "length_ratio"] == pytest.approx(1.0)


def test_class_path_and_parameter_on_the_command_line(tmp_path):
    out = tmp_path / "res"
    p = bench(*RUN, "planner=custom", TARGET, "+planner.max_range_m=1.0", "planner.name=near_only", f"out={out}",
              cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    m = ResultStore(out).load("missions")
    # a parameter reaches the class: every fire is farther than 1 m, so none is planned (rows, not drops)
    assert set(m["planner"]) == {"near_only"} and len(m) >= 1
    assert (m["status"] == "unreachable").all() and m["message"].str.contains("max_range_m=1").all()


def test_an_entry_point_names_a_plugin(tmp_path):
    site = tmp_path / "site"
    dist = site / "rangeplanner-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: rangeplanner\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[uavfire.planners]\nranged = plugin_planner:RangeLimitedPlanner\n")
    out = tmp_path / "res"
    p = bench(*RUN, "planner=custom", "planner.name=ranged", f"out={out}", cwd=tmp_path, pythonpath=(site, TESTS))
    assert p.returncode == 0, p.stderr[-3000:]
    assert set(ResultStore(out).load("missions")["planner"]) == {"ranged"}
    # and an entry point that is not installed is named, with the installed ones
    p = bench(*RUN, "planner=custom", "planner.name=absent", f"out={out}2", cwd=tmp_path, pythonpath=(site, TESTS))
    assert p.returncode == 2 and "planner.name='absent'" in p.stderr and "installed: ranged" in p.stderr
    assert not (tmp_path / "res2").exists()


@pytest.mark.parametrize("override, needle", [
    ("planner._target_=no_such_module.Planner", "planner._target_='no_such_module.Planner' cannot be imported"),
    ("planner._target_=plugin_planner.Missing", "module 'plugin_planner' has no attribute 'Missing'"),
    ("planner._target_=plugin_planner.NoPlanMethod", "does not implement the planner interface"),
    ("planner._target_=plugin_planner", "name a class as package.module.Class"),
    ("planner._target_=os.path.join", "must name a class"),
    ("planner._target_=plugin_planner.RangeLimitedPlanner planner.name=astar", "is a uavfire planner's name"),
    ("planner._target_=plugin_planner.RangeLimitedPlanner +planner.max_range_m=-1", "max_range_m=-1"),
    ("planner._target_=plugin_planner.RangeLimitedPlanner +planner.speed=3", "unexpected keyword argument 'speed'"),
    ("planner._target_=null", "planner._target_=None is not allowed"),
])
def test_a_bad_plugin_fails_at_start_naming_it(tmp_path, override, needle):
    out = tmp_path / "res"
    p = bench(*RUN, "planner=custom", *override.split(), f"out={out}", cwd=tmp_path)
    assert p.returncode == 2, p.stdout + p.stderr
    assert needle in p.stderr, p.stderr
    assert files(tmp_path) == []


def test_a_plugin_returning_the_wrong_type_is_a_row_not_a_crash(tmp_path):
    out = tmp_path / "res"
    p = bench(*RUN, "planner=custom", "planner._target_=plugin_planner.ReturnsDict", f"out={out}", cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    m = ResultStore(out).load("missions")
    assert (m["status"] == "error").all() and m["message"].str.contains("returned dict, not a").all()


def test_resolve_builds_a_plugin_config(monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    c = resolve(compose(["planner=custom", TARGET, "+planner.max_range_m=10"]))
    assert isinstance(c.planner, PluginConfig) and c.planner.name == "range_limited"
    assert c.planner.params == {"max_range_m": 10}
    # the colon form reaches nested attributes; a method is not a class
    with pytest.raises(ConfigError, match="must name a class"):
        resolve(compose(["planner=custom", "planner._target_=plugin_planner:ReturnsDict.plan"]))
