"""Fleet deconfliction overhead on a large city-like grid (issue 5 target: < 50 %).

A synthetic large city: 1000 x 1000 x 60 voxels of 5 m (5 x 5 km, 300 m high) with
random box buildings. Eight UAVs fly from one base to eight stand-off voxels
around one fire. Timed in the same run, with the same planner object and goals:

- ``independent``: the 8 flights planned with A* one by one, nothing else;
- ``resolve``: :func:`uavfire.fleet.plan_fleet` with ``method=resolve`` (the same
  8 A* plans, plus reservations, conflict resolution and the separation check);
- ``sipp``: ``method=sipp`` (space-time search instead of A*), for the report.

All eight are ready at t = 0 (no launch stagger), so the fleet meets real
conflicts: ground holds at the base and en-route waits. The target is
``resolve / independent < 1.5``. Smoothing is off in the timed
fleets (it is not deconfliction); its cost is reported separately.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from uavfire.fleet import FleetConfig, plan_fleet
from uavfire.fleet.goals import assign_goals
from uavfire.fleet.plan import fleet_radius_m
from uavfire.grid import VoxelGrid
from uavfire.planners.astar import AStar
from uavfire.problem import Problem
from uavfire.smoothing import smooth_path
from uavfire.uav import UAVSpec

TARGET_RATIO = 1.5
BASE = (20, 20, 0)
FIRE_GOAL = (420, 380, 12)


def large_city(seed: int = 0, n: int = 1000, nz: int = 60) -> VoxelGrid:
    rng = np.random.default_rng(seed)
    occ = np.zeros((nz, n, n), np.uint8)
    for _ in range(6000):
        x, y = rng.integers(0, n - 20, 2)
        w, d = rng.integers(3, 16, 2)
        h = int(min(nz - 4, rng.lognormal(2.3, 0.6)))  # median ~10 layers (50 m)
        occ[:h, y : y + d, x : x + w] = 1
    occ[:, BASE[1] - 3 : BASE[1] + 14, BASE[0] - 3 : BASE[0] + 14] = 0  # the base and an open warm-up goal
    g = FIRE_GOAL
    occ[:, g[1] - 8 : g[1] + 9, g[0] - 8 : g[0] + 9] = 0
    occ[: g[2] + 6, g[1] + 2 : g[1] + 8, g[0] - 3 : g[0] + 4] = 1  # the burning building, 10 m from the goal
    return VoxelGrid(occ, 5.0)


@pytest.fixture(scope="module")
def mission():
    grid = large_city()
    uav = UAVSpec()
    planner = AStar()
    cfg = FleetConfig(size=8, smooth=False)
    goals = assign_goals(grid, FIRE_GOAL, 8, 2 * fleet_radius_m(grid, cfg) + grid.cell_m, cfg.d_min_m, BASE)
    planner.plan(Problem(grid, BASE, tuple(goals[0]), uav))  # compile / load kernels, fault in buffers
    plan_fleet(grid, BASE, (30, 30, 3), uav, FleetConfig(size=2), planner)
    plan_fleet(grid, BASE, (30, 30, 3), uav, FleetConfig(size=2, method="sipp"), planner)
    return grid, uav, planner, goals


def test_fleet_deconfliction_overhead(benchmark, mission):
    grid, uav, planner, goals = mission
    # all eight ready at once: the worst case for deconfliction (with the default 5 s
    # stagger these flights meet no conflict at all)
    cfg = FleetConfig(size=8, smooth=False, launch_interval_s=0.0)
    times = {"independent": [], "resolve": [], "sipp": []}
    info = {}

    def one_round():
        t = time.perf_counter()
        for g in goals:
            assert planner.plan(Problem(grid, BASE, tuple(g), uav)).ok
        times["independent"].append(time.perf_counter() - t)
        t = time.perf_counter()
        r = plan_fleet(grid, BASE, goals, uav, cfg, planner)
        times["resolve"].append(time.perf_counter() - t)
        assert r.ok, r.message
        assert r.violations == []
        info["resolve"] = r
        t = time.perf_counter()
        s = plan_fleet(grid, BASE, goals, uav, FleetConfig(size=8, smooth=False, launch_interval_s=0.0, method="sipp"), planner)
        times["sipp"].append(time.perf_counter() - t)
        assert s.ok, s.message
        info["sipp"] = s

    benchmark.pedantic(one_round, rounds=2, iterations=1, warmup_rounds=0)
    best = {k: min(v) for k, v in times.items()}
    ratio = best["resolve"] / best["independent"]
    r, s = info["resolve"], info["sipp"]
    t = time.perf_counter()
    for lg in r.legs:
        smooth_path(grid, lg.path, uav, lg.wait_s, lg.ready_s)
    smooth_s = time.perf_counter() - t
    benchmark.extra_info.update({
        "independent_s": best["independent"], "resolve_s": best["resolve"], "sipp_s": best["sipp"],
        "resolve_over_independent": ratio, "sipp_over_independent": best["sipp"] / best["independent"],
        "smoothing_8_s": smooth_s, "conflicts": sum(lg.n_conflicts for lg in r.legs),
        "resolve_C2_s": r.arrival_s, "sipp_C2_s": s.arrival_s,
    })
    print(f"\n8 UAVs, large city: independent A* {best['independent']:.3f} s, resolve {best['resolve']:.3f} s "
          f"(x{ratio:.2f}), sipp {best['sipp']:.3f} s (x{best['sipp'] / best['independent']:.2f}); "
          f"smoothing 8 legs {smooth_s:.3f} s")
    print(f"conflicts resolved {sum(lg.n_conflicts for lg in r.legs)}, waits "
          f"{sum(lg.n_waits for lg in r.legs)} ({sum(lg.delay_s for lg in r.legs):.1f} s), shifts "
          f"{sum(lg.n_shifts for lg in r.legs)}; C2 resolve {r.arrival_s:.1f} s, sipp {s.arrival_s:.1f} s; "
          f"expansions A* {sum(lg.iterations for lg in r.legs)}, SIPP {sum(lg.iterations for lg in s.legs)}")
    assert ratio < TARGET_RATIO, f"deconfliction adds {100 * (ratio - 1):.0f} % (target < 50 %)"


def test_reservations_insert_long_chords(benchmark):
    """Reserving a long diagonal chord costs about what the same path cut into 5 m segments
    costs: the insert scans each row's reachable x-range, not a chord's whole index box
    (which grows with the cube of its length). A 7 km RRT*-like path across a 6 x 6 km,
    350 m grid, timed in CPU time in the same run both ways; the ratio long / short is the
    result (a box scan made it about 30; docs/fleet.md)."""
    from uavfire.fleet import Reservations, required_radius_m

    grid = VoxelGrid(np.zeros((70, 1200, 1200), np.uint8), 5.0)
    chords = np.array([[2.5, 2.5, 2.5], [2.5, 2.5, 40.0], [4000.0, 3000.0, 60.0], [5990.0, 5900.0, 80.0]])
    t_chords = np.array([0.0, 6.0, 230.0, 330.0])
    seg = np.linalg.norm(np.diff(chords, axis=0), axis=1)
    n = np.maximum(1, np.ceil(seg / 5.0)).astype(int)  # the same path, 5 m segments
    dense = np.vstack([chords[k] + np.outer(np.arange(n[k]) / n[k], chords[k + 1] - chords[k]) for k in range(3)]
                      + [chords[-1:]])
    t_dense = np.interp(np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))]),
                        np.concatenate([[0.0], np.cumsum(seg)]), t_chords)
    radius = required_radius_m(5.0, grid.cell_m)
    Reservations(grid, radius).insert(chords[:2], t_chords[:2], 0)  # compile / load
    cpu = {"long": [], "short": []}
    tables = {}

    def one_round():
        for name, pts, t in (("long", chords, t_chords), ("short", dense, t_dense)):
            res = Reservations(grid, radius, capacity=1 << 16)
            t0 = time.process_time()
            res.insert(pts, t, 0)
            cpu[name].append(time.process_time() - t0)
            tables[name] = res

    benchmark.pedantic(one_round, rounds=5, iterations=1, warmup_rounds=1)
    long_s, short_s = min(cpu["long"]), min(cpu["short"])
    ratio = long_s / short_s
    benchmark.extra_info.update(long_s=long_s, short_s=short_s, long_over_short=ratio,
                                voxels=tables["long"].n_voxels, dense_segments=len(dense) - 1)
    print(f"\nreserving a 7 km path: 3 chords {long_s * 1e3:.2f} ms, {len(dense) - 1} segments of 5 m "
          f"{short_s * 1e3:.2f} ms CPU (x{ratio:.2f}); {tables['long'].n_voxels} voxels")
    assert tables["long"].n_voxels == tables["short"].n_voxels  # the same tube
    assert ratio < 3.0, f"a long chord costs {ratio:.1f}x its 5 m segments: the insert scans more than the tube"
