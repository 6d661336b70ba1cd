"""Weighted A* (its own planner) and the planners on the pitch-limited move set."""

import math

import numpy as np
import pytest

from naive_motion import dijkstra_cost, legal
from naive_planners import random_city, random_free_voxel
from uavfire.config import compose, resolve
from uavfire.errors import ConfigError
from uavfire.grid import VoxelGrid
from uavfire.motion import move_set
from uavfire.planners import PLANNERS, make_planner
from uavfire.planners.astar import AStar
from uavfire.planners.improved_astar import ImprovedAStar
from uavfire.planners.weighted_astar import WeightedAStar
from uavfire.problem import Problem, Status
from uavfire.uav import UAVSpec


def _problem(seed, motion=None, max_yaw_deg=180.0):
    occ = random_city(seed)
    rng = np.random.default_rng(seed + 1000)
    return Problem(VoxelGrid(occ, cell_m=5.0), random_free_voxel(occ, rng), random_free_voxel(occ, rng),
                   uav=UAVSpec(max_yaw_deg=max_yaw_deg), motion=motion)


@pytest.mark.parametrize("seed", range(15))
@pytest.mark.parametrize("lattice", [False, True])
def test_weighted_astar_stays_within_w_of_the_optimum(seed, lattice):
    ms = move_set("pitch_limited", 30.0, 2, "anywhere") if lattice else None
    p = _problem(seed, ms)
    ref = AStar().plan(p)
    for w in (1.0, 1.5, 3.0):
        r = WeightedAStar(w=w).plan(p)
        assert r.ok == ref.ok
        if ref.ok:
            assert ref.length_m - 1e-9 <= r.length_m <= w * ref.length_m + 1e-9
            if w == 1.0:
                assert r.length_m == pytest.approx(ref.length_m)


def test_weighted_astar_is_a_registered_planner_with_checked_config():
    cfg = resolve(compose(["planner=weighted_astar", "planner.w=2.0"]))
    assert isinstance(make_planner(cfg.planner), WeightedAStar) and "weighted_astar" in PLANNERS
    for bad in ("0.5", "inf", "nan", "1000"):
        with pytest.raises(ConfigError, match=r"planner\.w"):
            resolve(compose(["planner=weighted_astar", f"planner.w={bad}"]))


@pytest.mark.parametrize("seed", range(10))
def test_every_a_star_variant_flies_legal_pitch_limited_moves(seed):
    ms = move_set("pitch_limited", 30.0, 2)
    p = _problem(seed, ms)
    occ = p.grid.occ
    moves = {tuple(int(c) for c in d) for d in ms.moves}
    ref = dijkstra_cost(occ, p.start, p.goal, moves)
    for planner in (AStar(), ImprovedAStar(), WeightedAStar(w=1.5)):
        r = planner.plan(p)
        if math.isinf(ref):
            assert r.status is Status.UNREACHABLE
            continue
        assert r.ok, (planner.name, r.message)
        if planner.name == "astar":
            assert r.length_m == pytest.approx(ref * 5.0)
        for v, d in zip(r.path[:-1], np.diff(r.path, axis=0)):
            d = tuple(int(c) for c in d)
            assert d in moves and legal(occ, v, d)
            if d[0] == 0 and d[1] == 0:  # vertical only in the start's or the goal's column
                assert tuple(v[:2]) in (tuple(p.start[:2]), tuple(p.goal[:2]))
            else:
                assert math.degrees(math.atan2(abs(d[2]), math.hypot(d[0], d[1]))) <= 30.0 + 1e-9


def test_improved_astar_as_written_trades_length_for_time():
    """eq. 16 with its time term: a climb that exact A* takes vertically at the goal is
    flown as a ramp sooner (or level around), never slower than the shortest path."""
    occ = np.zeros((12, 8, 40), np.uint8)
    ms = move_set("pitch_limited", 30.0, 2)
    p = Problem(VoxelGrid(occ, cell_m=5.0), (0, 3, 0), (39, 3, 11), motion=ms, takeoff_top_z=0)
    short, eq16 = AStar().plan(p), ImprovedAStar(neighbourhood="full").plan(p)
    assert short.ok and eq16.ok
    assert eq16.duration_s <= short.duration_s + 1e-9
    assert eq16.length_m >= short.length_m - 1e-9


@pytest.mark.parametrize("seed", range(12))
def test_the_yaw_limit_holds_on_every_turn_of_a_searched_path(seed):
    """eq. 14 in the search: no two consecutive moves turn by more than the limit."""
    ms = move_set("pitch_limited", 30.0, 2)
    free = _problem(seed, ms)
    for yaw in (90.0, 60.0):
        p = _problem(seed, ms, max_yaw_deg=yaw)
        for planner in (AStar(), ImprovedAStar()):
            r, ref = planner.plan(p), AStar().plan(free)
            if not r.ok:
                assert r.status in (Status.UNREACHABLE, Status.TIMEOUT)
                continue
            h = np.diff(r.path, axis=0)[:, :2].astype(float)
            h = h[np.hypot(h[:, 0], h[:, 1]) > 0]
            u = h / np.hypot(h[:, 0], h[:, 1])[:, None]
            turns = np.degrees(np.arccos(np.clip((u[1:] * u[:-1]).sum(axis=1), -1, 1)))
            assert turns.max(initial=0.0) <= yaw + 1e-6
            if planner.name == "astar":
                assert r.length_m >= ref.length_m - 1e-9  # a restriction: never shorter than the free optimum
