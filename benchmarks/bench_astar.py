"""Exact A* throughput on the MovingAI Simple.3dmap scenarios (issue 2 target: >= 2.5 M expansions/s).

Compile time is excluded from the timed rounds (the kernel is warmed up first) and
measured on its own, cold, in a subprocess with an empty numba cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

import pytest

from uavfire.io.movingai import read_benchmark
from uavfire.planners.astar import AStar

TARGET_EXPANSIONS_PER_S = 2.5e6


@pytest.fixture(scope="module")
def simple3d(movingai_dir):
    grid, scen = read_benchmark(movingai_dir / "Simple.3dmap", movingai_dir / "Simple.3dmap.3dscen")
    planner = AStar()
    planner.search(grid, scen[0].start, scen[0].goal)  # compile / load from cache, touch buffers
    return grid, scen, planner


def test_astar_simple3d_all_scenarios(benchmark, simple3d):
    grid, scen, planner = simple3d
    expansions = []

    def solve_all():
        total = 0
        for s in scen:
            code, exp, cost, _ = planner.search(grid, s.start, s.goal)
            total += exp
        expansions.append(total)

    benchmark.pedantic(solve_all, rounds=5, iterations=1, warmup_rounds=1)
    rate = expansions[-1] / benchmark.stats.stats.min
    benchmark.extra_info["expansions_per_round"] = expansions[-1]
    benchmark.extra_info["expansions_per_s"] = rate
    benchmark.extra_info["mean_us_per_query"] = benchmark.stats.stats.min / len(scen) * 1e6
    print(f"\nexact A*: {rate / 1e6:.2f} M expansions/s over {len(scen)} scenarios "
          f"({benchmark.stats.stats.min / len(scen) * 1e6:.0f} us/query, best round)")
    assert rate >= TARGET_EXPANSIONS_PER_S, f"{rate / 1e6:.2f} M expansions/s < target 2.5"


def test_astar_cold_compile_time(benchmark, movingai_dir):
    """Wall time of the first query with an empty numba cache (what CI pays)."""
    code = (
        "import time; from uavfire.io.movingai import read_map, read_scen; "
        "from uavfire.planners.astar import AStar; "
        f"g = read_map({str(movingai_dir / 'arena.map')!r}); "
        "t = time.perf_counter(); AStar().search(g, (1, 11, 0), (1, 12, 0)); print(time.perf_counter() - t)"
    )

    def cold():
        with tempfile.TemporaryDirectory() as d:
            env = {**os.environ, "NUMBA_CACHE_DIR": d}
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            return float(out.stdout.strip())

    seconds = benchmark.pedantic(cold, rounds=1, iterations=1)
    benchmark.extra_info["compile_s"] = seconds
    print(f"\nexact A* cold compile + first query: {seconds:.1f} s")
