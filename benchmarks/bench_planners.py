"""Benchmarks of improved A*, RRT* and APF (pytest-benchmark; kernels warmed before timing).

Run: ``.venv/bin/python -m pytest benchmarks/bench_planners.py -s`` (the numbers the issue
asks for are printed and stored in each benchmark's ``extra_info``).

- improved A* and weighted A* vs exact A* on the MovingAI Simple.3dmap scenarios (and improved
  A* on a synthetic city-like grid): expansion ratio (sum, per-mission mean and median) and
  length / time gap; weighted A* (the former improved A* default) holds the issue 4 target.
- RRT* iterations per second on a synthetic 1-million-voxel city-like grid.
- APF ms per mission across a synthetic large city (6.4 M voxels); the distance field
  and component labels are built once per grid and timed separately.
"""

import time

import numpy as np
import pytest

from uavfire.grid import VoxelGrid
from uavfire.io.movingai import read_benchmark
from uavfire.metrics import path_violations
from uavfire.planners.apf import APF, distance_field_cells
from uavfire.planners.astar import AStar
from uavfire.planners.common import free_components
from uavfire.planners.improved_astar import ImprovedAStar
from uavfire.planners.rrt_star import RRTStar
from uavfire.planners.weighted_astar import WeightedAStar
from uavfire.problem import Problem



def city_grid(nx, ny, nz, buildings, seed=0, band=None):
    """Random box buildings on a flat grid; ``band = (z_lo, z_hi)`` marks the rest no-fly."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((nz, ny, nx), np.uint8)
    for _ in range(buildings):
        x, y = rng.integers(0, nx - 12, 2)
        w, d = rng.integers(4, 14, 2)
        h = int(min(nz, rng.lognormal(np.log(nz / 3), 0.6)))
        occ[:h, y:y + d, x:x + w] = 1
    if band is not None:
        occ[: band[0]][occ[: band[0]] == 0] = 2
        occ[band[1]:][occ[band[1]:] == 0] = 2
    return VoxelGrid(occ, cell_m=5.0)


def missions(grid, n, seed=1, min_sep=0.5):
    """``n`` free start/goal pairs at least ``min_sep`` x the grid diagonal apart, same component."""
    rng = np.random.default_rng(seed)
    lab = free_components(grid)
    z, y, x = np.nonzero(grid.occ == 0)
    diag = np.hypot(grid.nx, grid.ny)
    out = []
    while len(out) < n:
        i, j = rng.integers(len(x), size=2)
        a, b = (x[i], y[i], z[i]), (x[j], y[j], z[j])
        if np.hypot(a[0] - b[0], a[1] - b[1]) >= min_sep * diag and lab[a[2], a[1], a[0]] == lab[b[2], b[1], b[0]]:
            out.append(Problem(grid, a, b))
    return out


def compare(problems, planner, ref):
    rs = [planner.plan(p) for p in problems]
    assert all(r.ok for r in rs)
    assert all(not path_violations(p.grid, r.path) for p, r in zip(problems, rs))
    e0 = np.array([r.iterations for r in ref], float)
    e = np.array([r.iterations for r in rs], float)
    lg = np.array([r.length_m / q.length_m - 1 for r, q in zip(rs, ref)])
    tg = np.array([r.duration_s / q.duration_s - 1 for r, q in zip(rs, ref)])
    rt = sum(q.runtime_s for q in ref) / sum(r.runtime_s for r in rs)
    return dict(missions=len(rs), runtime_ratio=rt, expansion_ratio_sum=e0.sum() / e.sum(), expansion_ratio_mean=float(np.mean(e0 / e)),
                expansion_ratio_median=float(np.median(e0 / e)), length_gap_mean_pct=100 * lg.mean(),
                length_gap_max_pct=100 * lg.max(), time_gap_mean_pct=100 * tg.mean())


@pytest.fixture(scope="module")
def simple(movingai_dir):
    grid, scen = read_benchmark(movingai_dir / "Simple.3dmap", movingai_dir / "Simple.3dmap.3dscen")
    idx = np.linspace(0, len(scen) - 1, 300).astype(int)
    problems = [Problem(grid, scen[i].start, scen[i].goal) for i in idx]
    astar = AStar()
    astar.plan(problems[0])
    return problems, [astar.plan(p) for p in problems]


@pytest.fixture(scope="module")
def city1m():
    return city_grid(200, 200, 25, 260, seed=0)


@pytest.mark.parametrize("variant", [
    dict(),  # eq. 16 as written (the config defaults): a 1 -> 0.5, b 0 -> 11.5, reduced neighbourhood, w = 1
    dict(b=5.0),  # time weighted (1 s = 5 m)
    dict(schedule="linear", a=1.0, b=0.0, a_end=0.5, b_end=10.0),
], ids=["default", "time_b5", "linear_schedule"])
def test_improved_astar_movingai(benchmark, simple, variant):
    """Improved A* against exact A* on Simple.3dmap: the gaps are measured, not targets (eq. 16 is a
    different objective, not a faster search; docs/planners.md)."""
    problems, ref = simple
    planner = ImprovedAStar(**variant)
    planner.plan(problems[0])
    stats = benchmark.pedantic(compare, args=(problems, planner, ref), rounds=1, iterations=1)
    benchmark.extra_info.update(stats)
    print("\nimproved_astar Simple.3dmap", variant, {k: round(v, 3) for k, v in stats.items()})


def test_weighted_astar_movingai(benchmark, simple):
    """The former improved A* default, now ``weighted_astar`` (w = 1.15): the issue 4 target, at least
    3x fewer expansions than exact A* at a mean length gap under 3 %."""
    problems, ref = simple
    planner = WeightedAStar()
    planner.plan(problems[0])
    stats = benchmark.pedantic(compare, args=(problems, planner, ref), rounds=1, iterations=1)
    benchmark.extra_info.update(stats)
    print("\nweighted_astar Simple.3dmap", {k: round(v, 3) for k, v in stats.items()})
    assert stats["expansion_ratio_mean"] >= 3.0 and stats["length_gap_mean_pct"] < 3.0


def test_improved_astar_city(benchmark, city1m):
    problems = missions(city1m, 12)
    astar = AStar()
    ref = [astar.plan(p) for p in problems]
    planner = ImprovedAStar()
    planner.plan(problems[0])
    stats = benchmark.pedantic(compare, args=(problems, planner, ref), rounds=1, iterations=1)
    benchmark.extra_info.update(stats)
    print("\nimproved_astar city 1M", {k: round(v, 3) for k, v in stats.items()})


def test_rrt_star_iterations_per_second(benchmark, city1m):
    problems = missions(city1m, 3, seed=2)
    planner = RRTStar(max_iterations=20_000, time_budget_s=60.0)
    RRTStar(max_iterations=200).plan(problems[0])  # compile / load the kernels

    def run():
        t0 = time.perf_counter()
        rs = [planner.plan(p) for p in problems]
        return rs, sum(r.iterations for r in rs) / (time.perf_counter() - t0)

    rs, ips = benchmark.pedantic(run, rounds=2, iterations=1)
    assert all(not r.ok or not path_violations(city1m, r.path) for r in rs)
    benchmark.extra_info.update(iterations_per_s=ips, solved=sum(r.ok for r in rs), voxels=city1m.occ.size)
    print(f"\nrrt_star city 1M: {ips:,.0f} iterations/s, solved {sum(r.ok for r in rs)}/{len(rs)}")
    assert ips >= 20_000


def test_apf_large_city(benchmark):
    grid = city_grid(400, 400, 40, 1200, seed=3, band=(2, 38))
    t0 = time.perf_counter()
    distance_field_cells(grid)
    free_components(grid)
    build_s = time.perf_counter() - t0
    problems = missions(grid, 10, seed=4, min_sep=0.8)
    planner = APF()
    planner.prepare(grid)
    planner.plan(problems[0])

    def run():
        return [planner.plan(p) for p in problems]

    rs = benchmark.pedantic(run, rounds=3, iterations=1)
    ms = 1000 * np.array([r.runtime_s for r in rs])
    ok = [r for r in rs if r.ok]
    assert all(not path_violations(grid, r.path) for r in ok)
    benchmark.extra_info.update(field_build_s=build_s, ms_mean=float(ms.mean()), ms_max=float(ms.max()),
                                solved=len(ok), missions=len(rs), voxels=grid.occ.size)
    print(f"\napf large city {grid.occ.size:,} voxels: field+labels {build_s:.2f} s once; "
          f"{ms.mean():.2f} ms mean, {ms.max():.2f} ms max per mission; solved {len(ok)}/{len(rs)}")
    assert ms.mean() < 50.0
