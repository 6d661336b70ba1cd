"""Planners on real city missions: the Monte Carlo cities and their fires (issue 4 targets).

- improved A* and weighted A* against exact A* on every fire of each city type (seed 0) from the
  base, on the planning grid (inflated by D_min): weighted A* (the former improved A* default)
  at least 3x fewer expansions at a mean length gap under 3 %; improved A*'s gaps measured.
- APF across the ``large`` city: under 50 ms per mission.
- RRT* iterations per second on the ``small`` city coarsened to about one million voxels.

Expansion counts are deterministic; only the timings depend on the machine's load.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from uavfire.config import compose, resolve
from uavfire.experiment import airspace, city_scenario
from uavfire.grid import VoxelGrid
from uavfire.metrics import path_violations
from uavfire.planners import make_planner
from uavfire.problem import Problem


def city_problems(city: str, seed: int = 0):
    cfg = resolve(compose([f"city={city}", f"seed={seed}"]))
    sc = city_scenario(cfg, seed)
    air = airspace(cfg, sc)
    problems = [Problem(air.plan_grid, sc.base, m.goal) for m in sc.missions]
    return cfg, air.plan_grid, problems


def planner(name: str, **over):
    cfg = resolve(compose([f"planner={name}", *[f"planner.{k}={v}" for k, v in over.items()]]))
    return make_planner(cfg.planner)


@pytest.mark.parametrize("name", ["improved_astar", "weighted_astar"])
@pytest.mark.parametrize("city", ["small", "dual", "large"])
def test_improved_astar_vs_astar_on_city_fires(benchmark, city, name):
    """Improved A* (eq. 16 as written) and weighted A* against exact A* on every fire of a city.

    Weighted A* (w = 1.15, the former improved A* default) holds the issue 4 target: at least
    3x fewer expansions at a mean length gap under 3 %. Improved A*'s gaps are measured only:
    eq. 16 is a different objective, not a faster search (docs/planners.md).
    """
    _cfg, grid, problems = city_problems(city)
    exact, improved = planner("astar"), planner(name)
    exact.plan(problems[0])
    improved.plan(problems[0])
    ref = [exact.plan(p) for p in problems]

    rs = benchmark.pedantic(lambda: [improved.plan(p) for p in problems], rounds=3, iterations=1)
    ok = [(a, b) for a, b in zip(ref, rs) if a.ok]
    assert all(b.ok for _, b in ok), f"{name} must reach every goal exact A* reaches"
    e0 = np.array([a.iterations for a, _ in ok], float)
    e1 = np.array([b.iterations for _, b in ok], float)
    gap = np.array([b.length_m / a.length_m - 1 for a, b in ok])
    tgap = np.array([b.duration_s / a.duration_s - 1 for a, b in ok])
    t_exact = sum(a.runtime_s for a, _ in ok)
    t_impr = sum(b.runtime_s for _, b in ok)
    info = dict(missions=len(ok), expansion_ratio_total=e0.sum() / e1.sum(), expansion_ratio_mean=float(np.mean(e0 / e1)),
                length_gap_mean_pct=100 * gap.mean(), length_gap_max_pct=100 * gap.max(),
                time_gap_mean_pct=100 * tgap.mean(), runtime_ratio=t_exact / t_impr)
    benchmark.extra_info.update(info)
    print(f"\n{name} vs exact A*, {city} city seed 0: " + ", ".join(f"{k}={v:.3g}" for k, v in info.items()))
    assert all(not path_violations(grid, b.path) for _, b in ok)
    if name == "weighted_astar":
        assert info["expansion_ratio_total"] >= 3.0
        assert info["length_gap_mean_pct"] < 3.0


def test_apf_across_the_large_city(benchmark):
    _cfg, grid, problems = city_problems("large")
    apf = planner("apf")
    apf.prepare(grid)
    apf.plan(problems[0])
    rs = benchmark.pedantic(lambda: [apf.plan(p) for p in problems], rounds=2, iterations=1)
    per = benchmark.stats.stats.min / len(problems) * 1e3
    solved = sum(r.ok for r in rs)
    benchmark.extra_info.update(ms_per_mission=per, solved=solved, missions=len(problems))
    print(f"\napf, large city ({grid.occ.size / 1e6:.0f} M voxels): {per:.2f} ms per mission, solved {solved}/{len(problems)}")
    assert per < 50.0


def test_rrt_star_iterations_per_second_on_a_city(benchmark):
    _cfg, grid, problems = city_problems("small")
    # coarsen the 11.5 M-voxel small city 2x in x and y to about 2.9 M, then crop to ~1 M voxels
    occ = grid.occ[:, ::2, ::2].copy()
    ny, nx = occ.shape[1:]
    occ = occ[:, ny // 2 - 72: ny // 2 + 72, nx // 2 - 72: nx // 2 + 72]
    g = VoxelGrid(occ, cell_m=10.0)
    free = np.argwhere(occ == 0)
    rng = np.random.default_rng(0)
    probs = []
    while len(probs) < 8:
        a, b = free[rng.choice(len(free), 2, replace=False)]
        if np.abs(a - b)[1:].sum() > 80:
            probs.append(Problem(g, tuple(a[::-1]), tuple(b[::-1])))
    rrt = planner("rrt_star", time_budget_s=10.0)
    rrt.plan(probs[0])

    def run():
        t0 = time.perf_counter()
        rs = [rrt.plan(p) for p in probs]
        return sum(r.iterations for r in rs) / (time.perf_counter() - t0)

    ips = benchmark.pedantic(run, rounds=2, iterations=1)
    benchmark.extra_info.update(iterations_per_s=ips, voxels=int(occ.size))
    print(f"\nrrt_star on a {occ.size / 1e6:.2f} M-voxel crop of the small city: {ips:,.0f} iterations/s")
    assert ips >= 20_000
