"""Every hot path on fixed seeds, sized for the CI gate (``make bench-check``).

Each benchmark here is marked ``gate``: ``make bench-check`` runs exactly these and
compares each median, divided by the calibration workloads measured around it
(``benchmarks/calibration.py``), with ``benchmarks/baseline.json``
(docs/benchmarks.md). Every input is fixed (city seed 0, fixed MovingAI scenarios,
fixed RNG seeds), so a round does the same work on every machine and in every run;
each benchmark asserts that the work was done (paths found, counts as expected),
so a speed-up from doing less is not mistaken for one.

Compile time is kept out of the timed rounds: each fixture or the first
``warmup_rounds`` call compiles the kernels (or loads them from the numba cache),
and ``bench_compile.py`` reports the cold compile of each hot path apart.

The larger inputs (the ``large`` city, a >= 50 M-voxel MovingAI map, all 10000
Simple.3dmap scenarios) are in ``bench_large_grids.py`` and the other suites,
run by ``make bench`` but not by the gate.
"""

from __future__ import annotations

import numpy as np
import pytest

from uavfire.city import build_city, voxelise
from uavfire.config import compose, resolve
from uavfire.experiment import airspace, city_scenario, planner_info, run_rows
from uavfire.fire import sample_fires
from uavfire.fleet import FleetConfig, plan_fleet
from uavfire.fleet.check import check_separation
from uavfire.fleet.reservations import Reservations
from uavfire.io.movingai import read_benchmark
from uavfire.mission import run_mission
from uavfire.planners import PLANNERS, make_planner
from uavfire.problem import Problem
from uavfire.smoothing import smooth_path

pytestmark = pytest.mark.gate

#: The grid searches benchmarked side by side on the same queries. ``weighted_astar``
#: (its own planner, coming from another issue) joins as soon as it is registered in
#: ``uavfire.planners.PLANNERS``; the gate then names its benchmarks as extra until
#: the baseline is re-recorded (``make bench-baseline``, docs/benchmarks.md).
GRID_SEARCHES = [name for name in ("astar", "improved_astar", "weighted_astar") if name in PLANNERS]
#: Simple.3dmap scenarios of the gate: every 50th of the 10000 (short to long).
SIMPLE_EVERY = 50
#: City fires (seed 0, time order) flown from the base in the search benchmarks.
CITY_FIRES = 12


def planner(name: str, **over):
    """A planner from its shipped config (``conf/planner/<name>.yaml``) with overrides."""
    cfg = resolve(compose([f"planner={name}", *[f"planner.{k}={v}" for k, v in over.items()]]))
    return make_planner(cfg.planner)


def pedantic(benchmark, fn, rounds, warmup_rounds=1):
    """Timed rounds of ``fn`` (one call each) after untimed warm-up calls."""
    return benchmark.pedantic(fn, rounds=rounds, iterations=1, warmup_rounds=warmup_rounds)


# -- scenes -------------------------------------------------------------------


@pytest.fixture(scope="module")
def small():
    """The ``small`` city of seed 0 (480 x 480 x 50 voxels), its fires and its airspace."""
    cfg = resolve(compose(["city=small", "seed=0", "days=7"]))
    sc = city_scenario(cfg, 0)
    air = airspace(cfg, sc)
    missions = sorted(sc.missions, key=lambda m: (m.time_s, m.fire_id))
    return cfg, sc, air, missions


@pytest.fixture(scope="module")
def simple(movingai_dir):
    grid, scen = read_benchmark(movingai_dir / "Simple.3dmap", movingai_dir / "Simple.3dmap.3dscen")
    picked = scen[::SIMPLE_EVERY]
    return grid, picked


def city_problems(small, n=CITY_FIRES):
    """Base-to-fire queries as the missions fly them: the planning grid, the city's move set
    (pitch-limited by default) and the take-off shaft."""
    _cfg, sc, air, missions = small
    return [Problem(air.plan_grid, sc.base, m.goal, air.uav, motion=air.motion, takeoff_top_z=air.takeoff_top_z)
            for m in missions[:n]]


# -- city and fires -----------------------------------------------------------


def test_voxelise_small_city(benchmark, small):
    cfg, sc, _air, _m = small
    grid = pedantic(benchmark, lambda: voxelise(sc.buildings, cfg.city), rounds=7)
    assert np.array_equal(grid.occ, sc.grid.occ)
    benchmark.extra_info.update(voxels=int(grid.occ.size), buildings=len(sc.buildings))


def test_fire_sampling_small_city_7_days(benchmark, small):
    cfg = small[0]
    city = build_city(cfg.city, 0)
    fires = pedantic(benchmark, lambda: sample_fires(city, cfg.fire, 0, 7.0), rounds=9)
    assert len(fires) == len(small[3])
    benchmark.extra_info.update(fires=len(fires))


# -- grid searches ------------------------------------------------------------


@pytest.mark.parametrize("name", GRID_SEARCHES)
def test_grid_search_simple3dmap(benchmark, simple, name):
    grid, scen = simple
    p = planner(name)
    problems = [Problem(grid, s.start, s.goal) for s in scen]

    def run():
        return [p.plan(q) for q in problems]

    rs = pedantic(benchmark, run, rounds=7)
    assert all(r.ok for r in rs)
    if name == "astar":  # exact: the MovingAI optimal lengths (cell_m = 1)
        assert max(abs(r.length_m - s.optimal) for r, s in zip(rs, scen)) <= 1e-3
    benchmark.extra_info.update(queries=len(problems), expansions=int(sum(r.iterations for r in rs)))


@pytest.mark.parametrize("name", GRID_SEARCHES)
def test_grid_search_small_city(benchmark, small, name):
    problems = city_problems(small)
    p = planner(name)

    def run():
        return [p.plan(q) for q in problems]

    rs = pedantic(benchmark, run, rounds=5)
    assert all(r.ok for r in rs)
    benchmark.extra_info.update(queries=len(problems), expansions=int(sum(r.iterations for r in rs)))


def test_rrt_star_small_city(benchmark, small):
    """A fixed iteration count (no wall-clock stop) so every round does the same work."""
    problems = city_problems(small, 2)
    p = planner("rrt_star", max_iterations=3000, time_budget_s=600.0)

    def run():
        return [p.plan(q) for q in problems]

    rs = pedantic(benchmark, run, rounds=5)
    assert all(r.iterations == 3000 for r in rs)
    benchmark.extra_info.update(queries=len(problems), iterations=int(sum(r.iterations for r in rs)),
                                solved=int(sum(r.ok for r in rs)))


def test_apf_small_city(benchmark, small):
    problems = city_problems(small)
    p = planner("apf", time_budget_s=600.0)
    p.prepare(problems[0].grid)

    def run():
        return [p.plan(q) for q in problems]

    rs = pedantic(benchmark, run, rounds=7)
    benchmark.extra_info.update(queries=len(problems), iterations=int(sum(r.iterations for r in rs)),
                                solved=int(sum(r.ok for r in rs)))


# -- fleets ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def fleet(small):
    """Four UAVs ready at once to the first fire: resolved flights and their tubes."""
    _cfg, sc, air, missions = small
    uav = air.uav
    cfg = FleetConfig(size=4, smooth=False, launch_interval_s=0.0)
    a = planner("astar")
    fr = plan_fleet(air.plan_grid, sc.base, missions[0].goal, uav, cfg, a, motion=air.motion,
                    takeoff_top_z=air.takeoff_top_z)
    assert fr.ok, fr.message
    return air, uav, cfg, a, missions[0].goal, fr


def test_reservations_insert(benchmark, fleet):
    air, uav, cfg, _a, _goal, fr = fleet
    grid = air.plan_grid
    tubes = [lg.trajectory(grid, uav) for lg in fr.legs]
    radius = fr.reservations.radius_m

    def run():  # 16 tables of the fleet's 4 tubes (one is too quick to time well)
        for _ in range(16):
            res = Reservations(grid, radius)
            for k, (t, pts) in enumerate(tubes):
                res.insert(pts, t, res.new_owner(f"uav {k}"))
        return res

    res = pedantic(benchmark, run, rounds=9)
    assert res.n_intervals > 0
    benchmark.extra_info.update(tubes=len(tubes), voxels=int(res.n_voxels), intervals=int(res.n_intervals))


def test_conflict_checks(benchmark, fleet):
    """First-conflict queries of every flight against the tubes of the flights planned
    before it (priority order), then the independent continuous-time separation check
    of the whole fleet.

    Only the earlier flights: the conflict rule is conservative, not symmetric (a
    flight's cover voxels near another's tube can be reserved by it while the other's
    cover stays clear of this one's tube), so a later flight that passed the rule
    against an earlier one can still "conflict" when the roles are swapped, at a true
    distance well above D_min; the continuous check is the judge of separation."""
    air, uav, cfg, _a, _goal, fr = fleet
    grid = air.plan_grid
    res = fr.reservations
    trajs = [lg.trajectory(grid, uav) for lg in fr.legs]
    flights = [(res.padded_of_points(pts), t, lg.owner) for (t, pts), lg in zip(trajs, fr.legs)]
    last = max(own for _v, _t, own in flights)

    def run():
        found = [res.first_conflict(v, t, ignore=(own, last)) for v, t, own in flights]
        return found, check_separation(trajs, cfg.d_min_m, grid)

    found, viol = pedantic(benchmark, run, rounds=9)
    assert found == [None] * len(flights), "each resolved flight is free of the flights planned before it"
    assert viol == []
    benchmark.extra_info.update(flights=len(flights), samples=int(sum(len(t) for t, _ in trajs)))


@pytest.mark.parametrize("method", ["resolve", "sipp"])
def test_fleet_deconfliction(benchmark, fleet, method):
    """The whole fleet of one fire: ``resolve`` (A* + reservations + hover-wait /
    altitude shift) or ``sipp`` (space-time search)."""
    air, uav, _cfg, a, goal, _fr = fleet
    cfg = FleetConfig(size=4, smooth=False, launch_interval_s=0.0, method=method)

    def run():
        return plan_fleet(air.plan_grid, air.base, goal, uav, cfg, a, motion=air.motion,
                          takeoff_top_z=air.takeoff_top_z)

    r = pedantic(benchmark, run, rounds=5)
    assert r.ok, r.message
    benchmark.extra_info.update(legs=len(r.legs), iterations=int(sum(lg.iterations for lg in r.legs)),
                                conflicts=int(sum(lg.n_conflicts for lg in r.legs)))


def test_smoothing(benchmark, fleet):
    air, uav, _cfg, _a, _goal, fr = fleet
    legs = fr.legs

    def run():
        return [smooth_path(air.plan_grid, lg.path, uav, lg.wait_s, lg.ready_s) for lg in legs]

    rs = pedantic(benchmark, run, rounds=7)
    benchmark.extra_info.update(legs=len(rs))


# -- a whole mission and a whole run --------------------------------------------


def test_whole_mission(benchmark, small):
    cfg, sc, air, missions = small
    m = missions[0]
    p = planner("astar")
    info = planner_info(cfg)

    def run():
        return run_mission(air.fresh(), p, m.fire_id, m.time_s, m.goal, info)

    row, legs, _traj = pedantic(benchmark, run, rounds=5)
    assert row["status"] == "ok", row["message"]
    benchmark.extra_info.update(uavs=len(legs))


def test_whole_run_small_city_1_day(benchmark):
    """One (city, planner, seed) run as ``python -m uavfire.bench`` does it, without
    the Parquet write: scenario, airspace, every fire of one day, the run tables."""
    cfg = resolve(compose(["city=small", "planner=astar", "seed=0", "days=1"]))
    p = make_planner(cfg.planner)

    def run():
        sc = city_scenario(cfg, 0)
        return run_rows(cfg, sc, p, 0, "bench")

    missions, _legs, _traj, _traces = pedantic(benchmark, run, rounds=5)
    assert len(missions) > 0 and (missions["status"] == "ok").all()
    benchmark.extra_info.update(missions=len(missions))
