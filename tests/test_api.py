"""The Python API: one call per job, the same config as the command line, the example script."""

from __future__ import annotations

import math

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import uavfire
from uavfire import api
from uavfire.errors import ConfigError

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def city():
    return api.build_city("small", seed=0)


def test_import_is_lazy_and_names_the_api():
    code = ("import sys, uavfire; assert not any(m.startswith(('numba', 'pandas', 'hydra')) for m in sys.modules), "
            "sorted(m for m in sys.modules if m.startswith(('numba', 'pandas', 'hydra')))")
    subprocess.run([sys.executable, "-c", code], check=True)
    for name in ("build_city", "sample_fires", "Problem", "PlanResult", "plan", "plan_fleet", "load_results", "AStar",
                 "ImprovedAStar", "WeightedAStar", "RRTStar", "APF"):
        assert name in uavfire.__all__ and getattr(uavfire, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        uavfire.nope  # noqa: B018


def test_city_and_fires_are_the_benchmarks(city):
    from uavfire.city import build_city
    from uavfire.config import compose, resolve
    from uavfire.fire import sample_fires

    cfg = resolve(compose(["city=small", "days=1.0"]))
    ref = build_city(cfg.city, 0)
    assert np.array_equal(city.grid.occ, ref.grid.occ) and city.base_voxel == ref.base_voxel
    assert api.sample_fires(city, days=1.0).equals(sample_fires(ref, cfg.fire, 0, 1.0))
    # a changed key is checked like the command line's
    with pytest.raises(ConfigError, match="city.cell_m"):
        api.build_city("small", 0, cell_m=-1.0)
    with pytest.raises(ConfigError, match="nope"):
        api.build_city("small", 0, nope=1)


def test_every_planner_takes_the_same_call(city):
    fire = api.sample_fires(city, days=1.0).iloc[0]
    problem = api.fire_problem(city, fire)
    assert problem.goal == (int(fire.goal_x), int(fire.goal_y), int(fire.goal_z)) and problem.t0_s == fire.time_s
    exact = api.plan(problem, "astar")
    assert exact.ok and exact.path[0].tolist() == list(problem.start) and exact.path[-1].tolist() == list(problem.goal)
    for name, params in [("improved_astar", {}), ("weighted_astar", {"w": 1.5}), ("rrt_star", {"time_budget_s": 1.0}),
                         ("apf", {})]:
        r = api.plan(problem, name, **params)
        assert r.status in ("ok", "timeout", "unreachable"), (name, r.message)
        if r.ok and name != "rrt_star":  # no lattice planner beats exact A* on length (eq. 6) over the same moves
            assert r.length_m >= exact.length_m - 1e-6, name
        elif r.ok:  # RRT*'s straight segments are not lattice moves: only the straight line bounds it
            assert r.length_m >= problem.grid.cell_m * math.dist(problem.start, problem.goal) - 1e-6, name
    # a planner object, a config and a name are the same planner
    assert api.plan(problem, uavfire.AStar()).length_m == exact.length_m
    assert api.plan(problem, uavfire.AStarConfig()).length_m == exact.length_m
    with pytest.raises(ConfigError, match="planner='nope'"):
        api.plan(problem, "nope")
    with pytest.raises(ConfigError, match="planner.w"):
        api.plan(problem, "weighted_astar", w=0.5)


def test_plan_fleet_and_load_results(city, tmp_path):
    fire = api.sample_fires(city, days=1.0).iloc[0]
    fr = api.plan_fleet(api.fire_problem(city, fire), "astar", ["fleet.size=3"])
    assert fr.ok and len(fr.legs) == 3 and len({tuple(lg.goal) for lg in fr.legs}) == 3
    assert not fr.violations
    with pytest.raises(ConfigError, match="out="):
        api.load_results(tmp_path / "none")


def test_example_script_runs_headless(tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, str(REPO / "examples" / "plan_one_fire.py"), "--out", str(tmp_path / "f.png")],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    lines = p.stdout.splitlines()
    assert lines[0].startswith("astar: ok") and lines[1].startswith("improved_astar: ok")
    png = (tmp_path / "f.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
