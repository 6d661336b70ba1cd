"""Exact A* on grids of >= 50 M voxels, where memory traffic per expansion decides the speed.

- the ``large`` city of seed 0 (101 M voxels at 5 m), on its planning grid
  (inflated by D_min), from the base to its fires farthest from the base, with the
  move set the missions fly (pitch-limited by default);
- a MovingAI-format voxel map of 50.3 M voxels (512 x 512 x 192) written at
  benchmark time into a temporary directory (never committed): random pillars and
  floating slabs, the layout of the MovingAI 3D game maps (mostly open volume with
  solid structures), with a ``.3dscen`` of long queries whose optimal lengths are
  this planner's own (the file is a speed input, not a correctness oracle; the
  correctness of exact A* against MovingAI's published optima is
  ``tests/test_movingai.py`` and ``bench_astar.py``).

Both are read the way users read them (``build_city``, ``read_benchmark``), so the
loaders are exercised too; their time is outside the timed rounds. The kernel is
compiled / loaded and its per-voxel buffers are faulted in by a warm-up query.
"""

from __future__ import annotations

import numpy as np
import pytest

from uavfire.config import compose, resolve
from uavfire.experiment import airspace, city_scenario
from uavfire.grid import VoxelGrid
from uavfire.io.movingai import read_benchmark
from uavfire.planners.astar import AStar
from uavfire.problem import Problem

#: Extent of the generated map (x, y, z): 50.3 M voxels.
MAP_SHAPE_XYZ = (512, 512, 192)
MAP_SEED = 20
MAP_QUERIES = 6
CITY_FIRES = 4


def pillar_map(shape_xyz=MAP_SHAPE_XYZ, seed: int = MAP_SEED) -> np.ndarray:
    """Occupancy (nz, ny, nx) of random pillars from the floor and floating slabs (about 2 % blocked)."""
    nx, ny, nz = shape_xyz
    rng = np.random.default_rng(seed)
    occ = np.zeros((nz, ny, nx), np.uint8)
    for _ in range(700):  # pillars
        x, y = rng.integers(0, [nx - 12, ny - 12])
        w, d = rng.integers(3, 12, 2)
        h = int(rng.integers(nz // 8, nz))
        occ[:h, y:y + d, x:x + w] = 1
    for _ in range(250):  # slabs: force climbs and descents
        x, y, z = rng.integers(0, [nx - 40, ny - 40, nz - 3])
        w, d = rng.integers(10, 40, 2)
        occ[z:z + 2, y:y + d, x:x + w] = 1
    return occ


def write_3dmap(path, occ: np.ndarray) -> None:
    """``voxel X Y Z`` then one blocked voxel ``x y z`` per line (the MovingAI 3D format)."""
    nz, ny, nx = occ.shape
    z, y, x = np.nonzero(occ)
    with open(path, "w") as f:
        f.write(f"voxel {nx} {ny} {nz}\n")
        np.savetxt(f, np.column_stack([x, y, z]), fmt="%d")


def write_3dscen(path, map_name: str, queries) -> None:
    """``version 1``, the map name, then ``sx sy sz gx gy gz optimal ratio`` per query."""
    with open(path, "w") as f:
        f.write(f"version 1\n{map_name}\n")
        for (s, g, cost) in queries:
            octile = np.linalg.norm(np.subtract(g, s))
            f.write(f"{s[0]} {s[1]} {s[2]} {g[0]} {g[1]} {g[2]} {cost:.6f} {cost / octile:.6f}\n")


def long_queries(grid: VoxelGrid, planner: AStar, n: int, seed: int):
    """``n`` reachable (start, goal, cost) at least 0.6 x the map's horizontal diagonal apart."""
    rng = np.random.default_rng(seed)
    z, y, x = np.nonzero(grid.occ == 0)
    diag = np.hypot(grid.nx, grid.ny)
    out = []
    while len(out) < n:
        i, j = rng.integers(len(x), size=2)
        a, b = (int(x[i]), int(y[i]), int(z[i])), (int(x[j]), int(y[j]), int(z[j]))
        if np.hypot(a[0] - b[0], a[1] - b[1]) < 0.6 * diag:
            continue
        r = planner.plan(Problem(grid, a, b))
        if r.ok:
            out.append((a, b, r.length_m / grid.cell_m))
    return out


def write_city_map(d, planner: AStar, n_queries: int = MAP_QUERIES):
    """The ``large`` city's planning grid (seed 0; its inflated occupancy, 100.8 M voxels) as
    ``large_city.3dmap`` with ``n_queries`` long grid26 queries in its ``.3dscen``, in
    directory ``d``: the city searched by the MovingAI rule, so that the C++ reference
    (which reads only that format) can search it too. Returns the two paths."""
    import pandas as pd

    cfg = resolve(compose(["city=large", "seed=0", "days=7"]))
    occ = airspace(cfg, city_scenario(cfg, 0)).plan_grid.occ
    grid = VoxelGrid(occ, cell_m=1.0)  # unit cells: MovingAI's costs
    queries = long_queries(grid, planner, n_queries, MAP_SEED + 2)
    map_path, scen_path = d / "large_city.3dmap", d / "large_city.3dmap.3dscen"
    nz, ny, nx = occ.shape
    z, y, x = np.nonzero(occ)
    with open(map_path, "w") as f:  # write_3dmap's format; 10.8 M lines, written by pandas' C writer
        f.write(f"voxel {nx} {ny} {nz}\n")
        pd.DataFrame({"x": x, "y": y, "z": z}).to_csv(f, sep=" ", header=False, index=False)
    write_3dscen(scen_path, "large_city.3dmap", queries)
    return map_path, scen_path


def write_generated_map(d, planner: AStar):
    """Write ``pillars.3dmap`` and its ``.3dscen`` into directory ``d``; returns their paths."""
    occ = pillar_map()
    queries = long_queries(VoxelGrid(occ, cell_m=1.0), planner, MAP_QUERIES, MAP_SEED + 1)
    map_path, scen_path = d / "pillars.3dmap", d / "pillars.3dmap.3dscen"
    write_3dmap(map_path, occ)
    write_3dscen(scen_path, "pillars.3dmap", queries)
    grid, _ = read_benchmark(map_path, scen_path)
    assert np.array_equal(grid.occ != 0, occ != 0), "the .3dmap round trip changed the map"
    return map_path, scen_path


@pytest.fixture(scope="module")
def generated_map(tmp_path_factory):
    planner = AStar()
    map_path, scen_path = write_generated_map(tmp_path_factory.mktemp("movingai_large"), planner)
    grid, scen = read_benchmark(map_path, scen_path)
    return grid, scen, planner


def test_astar_generated_movingai_50m_voxels(benchmark, generated_map):
    grid, scen, planner = generated_map
    assert grid.occ.size >= 50_000_000
    problems = [Problem(grid, s.start, s.goal) for s in scen]
    rs = benchmark.pedantic(lambda: [planner.plan(p) for p in problems], rounds=3, iterations=1, warmup_rounds=1)
    assert all(r.ok for r in rs)
    assert max(abs(r.length_m - s.optimal) for r, s in zip(rs, scen)) <= 1e-3
    exp = int(sum(r.iterations for r in rs))
    benchmark.extra_info.update(voxels=int(grid.occ.size), blocked=int(np.count_nonzero(grid.occ)), queries=len(rs),
                                expansions=exp, expansions_per_s=exp / benchmark.stats.stats.median)


@pytest.fixture(scope="module")
def large_city():
    cfg = resolve(compose(["city=large", "seed=0", "days=7"]))
    sc = city_scenario(cfg, 0)
    air = airspace(cfg, sc)
    # the fires farthest from the base (ties by id): long flights across the city
    bx, by, _ = sc.base
    missions = sorted(sc.missions, key=lambda m: (-np.hypot(m.goal[0] - bx, m.goal[1] - by), m.fire_id))[:CITY_FIRES]
    problems = [Problem(air.plan_grid, sc.base, m.goal, air.uav, motion=air.motion, takeoff_top_z=air.takeoff_top_z)
                for m in missions]
    planner = AStar()
    planner.plan(problems[0])  # compile / load, fault in the buffers
    return air.plan_grid, problems, planner


@pytest.mark.gate
@pytest.mark.memory_bound  # its time varies 0.96-3.3 s between processes on an unchanged tree
def test_astar_large_city(benchmark, large_city):
    grid, problems, planner = large_city
    assert grid.occ.size >= 50_000_000
    rs = benchmark.pedantic(lambda: [planner.plan(p) for p in problems], rounds=3, iterations=1, warmup_rounds=0)
    assert all(r.ok for r in rs)
    exp = int(sum(r.iterations for r in rs))
    benchmark.extra_info.update(voxels=int(grid.occ.size), queries=len(rs), expansions=exp,
                                expansions_per_s=exp / benchmark.stats.stats.median)
