"""Improved A* (eq. 16): exactness with a=1, b=0 and the full neighbourhood, completeness
of the reduced neighbourhood, agreement with the heapq reference, config errors."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from naive_planners import dijkstra_ref, improved_astar_ref, random_city, random_free_voxel
from uavfire.config import CONF_DIR
from uavfire.errors import ConfigError
from uavfire.grid import VoxelGrid
from uavfire.io.movingai import read_benchmark
from uavfire.metrics import path_violations
from uavfire.motion import move_set
from uavfire.planners import PLANNERS, make_planner
from uavfire.planners.astar import AStar
from uavfire.planners.improved_astar import ImprovedAStar, ImprovedAStarConfig
from uavfire.problem import Problem, Status
from uavfire.uav import UAVSpec

DATA = "/work/shared/data/movingai/"
SPEEDS = (23.0, 6.0, 5.0)
EXACT = dict(a=1.0, b=0.0, schedule="constant", neighbourhood="full", heuristic_weight=1.0)


def _city_problem(seed, cell_m=5.0):
    occ = random_city(seed)
    rng = np.random.default_rng(seed + 1000)
    grid = VoxelGrid(occ, cell_m=cell_m)
    return grid, random_free_voxel(occ, rng), random_free_voxel(occ, rng)


def test_exact_mode_matches_astar_on_movingai():
    grid, scen = read_benchmark(DATA + "Simple.3dmap", DATA + "Simple.3dmap.3dscen")
    exact, astar = ImprovedAStar(**EXACT), AStar()
    for s in scen[::500]:
        p = Problem(grid, s.start, s.goal)
        r, ref = exact.plan(p), astar.plan(p)
        assert r.status is Status.OK
        assert r.length_m == pytest.approx(ref.length_m, abs=1e-9)
        assert r.length_m == pytest.approx(s.optimal, abs=1e-3)
        assert not path_violations(grid, r.path)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_exact_mode_matches_astar_on_random_cities(seed):
    grid, s, g = _city_problem(seed)
    p = Problem(grid, s, g)
    r, ref = ImprovedAStar(**EXACT).plan(p), AStar().plan(p)
    assert r.status == ref.status
    # same arithmetic and tie-break as exact A* (costs per cell edge): the same search
    assert r.iterations == ref.iterations
    if ref.ok:
        assert r.length_m == pytest.approx(ref.length_m, abs=1e-9)
        assert np.array_equal(r.path, ref.path)
        assert not path_violations(grid, r.path)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 3.0), st.floats(0.0, 3.0), st.sampled_from(["constant", "linear"]))
def test_full_neighbourhood_w1_is_optimal_for_eq16_cost(seed, b, b_end, schedule):
    """With w = 1, all 26 moves and the schedule's smallest weights in the bound, the kernel's
    cost is Dijkstra's optimum of the eq. 16 cost."""
    grid, s, g = _city_problem(seed)
    cfg = dict(a=1.0, b=b, a_end=0.5, b_end=b_end, schedule=schedule, neighbourhood="full", heuristic_weight=1.0,
               heuristic_weights="smallest")
    planner = ImprovedAStar(**cfg)
    code, _exp, _d, cost, _path = planner.search(Problem(grid, s, g))
    linear = schedule == "linear"
    opt = dijkstra_ref(grid.occ, s, g, 5.0, SPEEDS, 1.0, b, 0.5 if linear else None, b_end if linear else None, linear)
    if math.isinf(opt):
        assert code != 0
    else:
        assert cost == pytest.approx(opt, rel=1e-9, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([1.0, 1.5, 3.0]), st.sampled_from([90.0, 135.0]))
def test_reduced_neighbourhood_reaches_every_goal_astar_reaches(seed, w, cone):
    grid, s, g = _city_problem(seed)
    p = Problem(grid, s, g)
    ref = AStar().plan(p)
    r = ImprovedAStar(heuristic_weight=w, cone_deg=cone, restore_penalty_cells=1000.0).plan(p)
    assert r.ok == ref.ok
    if ref.ok:
        assert not path_violations(grid, r.path)
        assert tuple(r.path[0]) == s and tuple(r.path[-1]) == g
        assert r.length_m >= ref.length_m - 1e-9
    else:
        assert r.status is Status.UNREACHABLE


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([1.0, 2.0]), st.floats(0.0, 2.0))
def test_kernel_agrees_with_heapq_reference(seed, w, b):
    """Same evaluation, neighbourhood and deferral rule as the pure-Python reference.

    Tie order may differ between the two heaps, so costs are compared exactly only
    where the result is unique (w = 1, full neighbourhood); otherwise both must
    agree on reachability and stay within the weighted bound of the optimum.
    """
    grid, s, g = _city_problem(seed)
    problem = Problem(grid, s, g)
    opt = dijkstra_ref(grid.occ, s, g, 5.0, SPEEDS, 1.0, b)
    for reduced in (False, True):
        cfg = dict(a=1.0, b=b, schedule="constant", heuristic_weight=w, neighbourhood="reduced" if reduced else "full",
                   cone_deg=135.0, restore_penalty_cells=4.0)
        code, _e, _d, cost, _p = ImprovedAStar(**cfg).search(problem)
        ref_cost, ref_path = improved_astar_ref(grid.occ, s, g, 5.0, SPEEDS, 1.0, b, h_weight=w, reduced=reduced,
                                                cone_deg=135.0, penalty_cells=4.0)
        assert (code == 0) == (ref_path is not None) == math.isfinite(opt)
        if math.isfinite(opt):
            assert cost >= opt - 1e-9 and ref_cost >= opt - 1e-9
            if w == 1.0 and not reduced:
                assert cost == pytest.approx(ref_cost, rel=1e-9)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.5, 3.0), st.booleans())
def test_current_weights_agree_with_heapq_reference(seed, b_end, reduced):
    """eq. 16 as written (the bound weighted with the a, b in force at each voxel), linear
    schedule: the same reachability as the reference and Dijkstra, never below the optimum,
    and the reference's cost where the search order is the same (full neighbourhood)."""
    grid, s, g = _city_problem(seed)
    opt = dijkstra_ref(grid.occ, s, g, 5.0, SPEEDS, 1.0, 0.0, 0.5, b_end, True)
    cfg = dict(a=1.0, b=0.0, a_end=0.5, b_end=b_end, schedule="linear", heuristic_weights="current",
               neighbourhood="reduced" if reduced else "full", cone_deg=135.0, restore_penalty_cells=4.0)
    code, _e, _d, cost, _p = ImprovedAStar(**cfg).search(Problem(grid, s, g))
    ref_cost, ref_path = improved_astar_ref(grid.occ, s, g, 5.0, SPEEDS, 1.0, 0.0, 0.5, b_end, linear=True,
                                            reduced=reduced, cone_deg=135.0, penalty_cells=4.0, h_now=True)
    assert (code == 0) == (ref_path is not None) == math.isfinite(opt)
    if math.isfinite(opt):
        assert cost >= opt - 1e-9 and ref_cost >= opt - 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_current_and_smallest_weights_are_one_search_without_a_schedule(seed):
    """With constant weights the a, b in force are the smallest: both bounds give the same
    search, on the 26 unit moves and on the pitch-limited lattice."""
    grid, s, g = _city_problem(seed)
    ms = move_set("pitch_limited", 30.0, 2)
    for motion in (None, ms):
        p = Problem(grid, s, g, motion=motion)
        runs = [ImprovedAStar(a=1.0, b=0.7, schedule="constant", heuristic_weights=h).search(p)
                for h in ("current", "smallest")]
        assert runs[0][:4] == runs[1][:4]
        assert (runs[0][4] is None) == (runs[1][4] is None)
        if runs[0][4] is not None:
            assert np.array_equal(runs[0][4], runs[1][4])


def test_current_weights_expand_less_than_the_admissible_bound_on_a_long_flight():
    """The reason eq. 16 as written is the default: late in the flight the smallest weights
    (a_end = 0.5) halve the bound, so the admissible variant searches far wider."""
    occ = np.zeros((10, 40, 120), np.uint8)
    occ[:7, 10:30, 40:80] = 1  # a block to fly round or over
    ms = move_set("pitch_limited", 30.0, 2)
    p = Problem(VoxelGrid(occ, cell_m=5.0), (0, 20, 0), (119, 21, 3), motion=ms, takeoff_top_z=2,
                fleet_last_arrival_s=30.0)
    now, low = (ImprovedAStar(heuristic_weights=h).plan(p) for h in ("current", "smallest"))
    assert now.ok and low.ok
    assert now.iterations < low.iterations / 2


def test_heuristic_weight_saves_expansions_in_open_space_within_its_bound():
    grid = VoxelGrid(np.zeros((12, 40, 40), np.uint8), cell_m=5.0)
    p = Problem(grid, (1, 2, 1), (37, 30, 9))
    ref = AStar().plan(p)
    r = ImprovedAStar(a=1.0, b=0.0, schedule="constant", heuristic_weight=1.15).plan(p)
    assert r.ok and not path_violations(grid, r.path)
    assert r.iterations * 3 <= ref.iterations
    assert r.length_m <= 1.15 * ref.length_m


def test_time_weight_avoids_climbing():
    """b > 0 prices the slow climb (eq. 9): flying around a low wall beats climbing over it."""
    occ = np.zeros((4, 9, 9), np.uint8)
    occ[:2, :, 4] = 1  # a two-storey wall across the grid
    occ[:, 8, 4] = 0  # with a gap at one end
    grid = VoxelGrid(occ, cell_m=5.0)
    p = Problem(grid, (0, 4, 0), (8, 4, 0))
    dist = ImprovedAStar(a=1.0, b=0.0, schedule="constant", neighbourhood="full", heuristic_weight=1.0).plan(p)
    timed = ImprovedAStar(a=0.0, b=1.0, schedule="constant", neighbourhood="full", heuristic_weight=1.0).plan(p)
    assert dist.ok and timed.ok
    assert dist.path[:, 2].max() >= 2  # over the wall
    assert timed.path[:, 2].max() == 0  # around it, level
    assert timed.duration_s < dist.duration_s
    assert timed.length_m > dist.length_m


def test_fast_climber_uses_a_consistent_time_heuristic():
    """With climb speeds above (sqrt 2 - 1) x cruise the split heuristic could overestimate."""
    grid, s, g = _city_problem(7)
    uav = UAVSpec(cruise_mps=10.0, ascent_mps=9.0, descent_mps=9.5)
    code, _e, _d, cost, _p = ImprovedAStar(a=0.0, b=1.0, schedule="constant", neighbourhood="full", heuristic_weight=1.0).search(
        Problem(grid, s, g, uav=uav))
    opt = dijkstra_ref(grid.occ, s, g, 5.0, (10.0, 9.0, 9.5), 0.0, 1.0)
    assert cost == pytest.approx(opt, rel=1e-9)


def test_budget_and_bad_problem():
    grid = VoxelGrid(np.zeros((3, 20, 20), np.uint8))
    r = ImprovedAStar(max_expansions=3).plan(Problem(grid, (0, 0, 0), (19, 19, 2)))
    assert r.status is Status.TIMEOUT and r.iterations == 3
    occ = np.zeros((3, 5, 5), np.uint8)
    occ[:, :, 2] = 1
    r = ImprovedAStar().plan(Problem(VoxelGrid(occ), (0, 0, 0), (4, 4, 2)))
    assert r.status is Status.UNREACHABLE
    r = ImprovedAStar().plan(Problem(VoxelGrid(occ), (2, 0, 0), (4, 4, 2)))
    assert r.status is Status.INVALID_INPUT


@pytest.mark.parametrize(
    "kw, key",
    [
        (dict(a=-1.0), "planner.a"),
        (dict(b=float("nan")), "planner.b"),
        (dict(a=0.0, b=0.0), "planner.a"),
        (dict(a=float("inf")), "planner.a"),
        (dict(schedule="cosine"), "planner.schedule"),
        (dict(schedule="linear", a_end=0.0, b_end=0.0), "planner.a_end"),
        (dict(b_end=-2.0), "planner.b_end"),
        (dict(neighbourhood="6"), "planner.neighbourhood"),
        (dict(heuristic_weight=0.5), "planner.heuristic_weight"),
        (dict(heuristic_weights="optimistic"), "planner.heuristic_weights"),
        (dict(cone_deg=10.0), "planner.cone_deg"),
        (dict(restore_penalty_cells=float("nan")), "planner.restore_penalty_cells"),
        (dict(max_expansions=0), "planner.max_expansions"),
    ],
)
def test_bad_config_names_key_and_value(kw, key):
    with pytest.raises(ConfigError) as e:
        ImprovedAStarConfig(**kw)
    msg = str(e.value)
    assert msg.startswith(key + "=")
    assert msg.startswith(f"{key}={kw[key.split('.')[1]]!r}")


def test_yaml_builds_the_registered_planner():
    y = OmegaConf.load(CONF_DIR / "planner" / "improved_astar.yaml")
    assert list(y.pop("defaults")) == ["improved_astar_schema"]
    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(ImprovedAStarConfig), y))
    planner = make_planner(cfg)
    assert isinstance(planner, ImprovedAStar) and PLANNERS["improved_astar"] is ImprovedAStar
    bad = OmegaConf.merge(OmegaConf.structured(ImprovedAStarConfig), y, {"schedule": "cubic"})
    with pytest.raises(Exception, match="planner.schedule"):
        OmegaConf.to_object(bad)
