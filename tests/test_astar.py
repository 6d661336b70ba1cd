"""Exact A* against plain Dijkstra references, hand-drawn grids and hypothesis grids."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import dijkstra_python, dijkstra_scipy, path_is_legal, path_length_cells
from uavfire.grid import VoxelGrid
from uavfire.metrics import path_violations
from uavfire.planners.astar import AStar
from uavfire.planners.common import KernelCode
from uavfire.planners.heap import entry_heap_new
from uavfire.problem import Problem, Status


def plan(occ, start, goal, cell_m=1.0, **kw):
    return AStar(**kw).plan(Problem(VoxelGrid(np.asarray(occ, np.uint8), cell_m=cell_m), start, goal))


def test_straight_and_diagonal_costs_on_an_empty_grid():
    occ = np.zeros((4, 5, 6), np.uint8)
    r = plan(occ, (0, 0, 0), (5, 0, 0))
    assert r.status is Status.OK and r.length_m == pytest.approx(5.0)
    r = plan(occ, (0, 0, 0), (3, 3, 3))
    assert r.length_m == pytest.approx(3 * math.sqrt(3))
    r = plan(occ, (0, 0, 0), (5, 2, 1))
    assert r.length_m == pytest.approx(math.sqrt(3) + math.sqrt(2) + 3)
    assert len(r.path) == 6 and tuple(r.path[0]) == (0, 0, 0) and tuple(r.path[-1]) == (5, 2, 1)


def test_no_corner_cutting_in_2d():
    # . #      a diagonal from (0,0) to (1,1) would cut the blocked corner (1,0)
    # . .
    occ = np.zeros((1, 2, 2), np.uint8)
    occ[0, 0, 1] = 1
    r = plan(occ, (0, 0, 0), (1, 1, 0))
    assert r.length_m == pytest.approx(2.0)
    assert [tuple(p) for p in r.path] == [(0, 0, 0), (0, 1, 0), (1, 1, 0)]


def test_3d_diagonal_needs_the_whole_box_free():
    occ = np.zeros((2, 2, 2), np.uint8)
    occ[1, 0, 0] = 1  # the voxel above the start: the 3-axis diagonal must go around
    r = plan(occ, (0, 0, 0), (1, 1, 1))
    assert r.length_m == pytest.approx(1 + math.sqrt(2))


def test_wall_forces_a_detour_and_cell_size_scales_length():
    occ = np.zeros((1, 5, 5), np.uint8)
    occ[0, 0:4, 2] = 1
    r1 = plan(occ, (0, 0, 0), (4, 0, 0))
    r5 = plan(occ, (0, 0, 0), (4, 0, 0), cell_m=5.0)
    assert r1.length_m == pytest.approx(dijkstra_python(occ, (0, 0, 0), (4, 0, 0)))
    assert r5.length_m == pytest.approx(5 * r1.length_m)
    assert not path_violations(VoxelGrid(occ, 5.0), r5.path)


def test_unreachable_goal_is_a_status_not_an_error():
    occ = np.zeros((1, 3, 5), np.uint8)
    occ[0, :, 2] = 1
    r = plan(occ, (0, 0, 0), (4, 0, 0))
    assert r.status is Status.UNREACHABLE and r.path.shape == (0, 3) and math.isnan(r.length_m)
    assert r.iterations == 6  # every free voxel left of the wall was expanded


@pytest.mark.parametrize(
    "start, goal, needle",
    [((0, 0, 0), (9, 0, 0), "outside the grid"), ((-1, 0, 0), (1, 0, 0), "outside the grid"),
     ((1, 1, 0), (0, 0, 0), "inside an obstacle"), ((0, 0, 0), (1, 1, 0), "inside an obstacle")],
)
def test_bad_start_or_goal_is_invalid_input(start, goal, needle):
    occ = np.zeros((1, 3, 3), np.uint8)
    occ[0, 1, 1] = 1
    r = plan(occ, start, goal)
    assert r.status is Status.INVALID_INPUT and needle in r.message


def test_expansion_budget_ends_in_timeout():
    occ = np.zeros((1, 30, 30), np.uint8)
    occ[0, 1:30, 15] = 1
    r = plan(occ, (0, 29, 0), (29, 29, 0), max_expansions=10)
    assert r.status is Status.TIMEOUT and r.iterations == 10


def test_buffers_are_reused_without_leaking_state_between_queries():
    occ = np.zeros((3, 8, 8), np.uint8)
    occ[:, 2:6, 4] = 1
    grid = VoxelGrid(occ, 1.0)
    planner = AStar()
    pairs = [((0, 0, 0), (7, 7, 2)), ((7, 3, 1), (0, 3, 1)), ((0, 0, 0), (7, 7, 2))]
    lengths = [planner.plan(Problem(grid, s, g)).length_m for s, g in pairs]
    assert lengths[0] == lengths[2]
    assert lengths[1] == pytest.approx(dijkstra_python(occ, (7, 3, 1), (0, 3, 1)))
    assert planner.buffers(grid).gen == 3


def test_waypoint_times_follow_eq9_speeds():
    occ = np.zeros((3, 1, 3), np.uint8)
    r = plan(occ, (0, 0, 0), (0, 0, 2), cell_m=5.0)  # straight up, 10 m at 6 m/s
    assert r.duration_s == pytest.approx(10 / 6.0)
    r = plan(occ, (0, 0, 2), (0, 0, 0), cell_m=5.0)  # straight down at 5 m/s
    assert r.duration_s == pytest.approx(2.0)


@st.composite
def grids(draw):
    nx, ny, nz = draw(st.integers(2, 7)), draw(st.integers(2, 7)), draw(st.integers(1, 4))
    density = draw(st.floats(0.0, 0.45))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    occ = (rng.random((nz, ny, nx)) < density).astype(np.uint8)
    free = np.argwhere(occ == 0)
    if len(free) < 2:
        occ[:] = 0
        free = np.argwhere(occ == 0)
    a, b = rng.choice(len(free), 2, replace=False)
    start = tuple(int(c) for c in free[a][::-1])
    goal = tuple(int(c) for c in free[b][::-1])
    return occ, start, goal


@settings(max_examples=150, deadline=None)
@given(grids())
def test_astar_cost_equals_dijkstra_on_random_grids(case):
    occ, start, goal = case
    r = plan(occ, start, goal)
    want = dijkstra_python(occ, start, goal)
    if math.isinf(want):
        assert r.status is Status.UNREACHABLE
    else:
        assert r.status is Status.OK
        assert r.length_m == pytest.approx(want, abs=1e-9)
        assert path_is_legal(occ, r.path)
        assert path_length_cells(r.path) == pytest.approx(want, abs=1e-9)


@settings(max_examples=25, deadline=None)
@given(grids())
def test_python_reference_agrees_with_scipy_oracle(case):
    occ, start, goal = case
    assert dijkstra_python(occ, start, goal) == pytest.approx(dijkstra_scipy(occ, start, goal))


def test_a_full_heap_is_grown_outside_the_kernel_and_the_search_resumes():
    occ = np.zeros((6, 12, 12), np.uint8)
    occ[:5, 3:9, 6] = 1
    grid = VoxelGrid(occ, 1.0)
    planner = AStar()
    planner._heap = entry_heap_new(27)  # room for one expansion: every few expansions the kernel stops
    r = planner.plan(Problem(grid, (0, 0, 0), (11, 11, 5)))
    assert r.status is Status.OK
    assert r.length_m == pytest.approx(dijkstra_python(occ, (0, 0, 0), (11, 11, 5)), abs=1e-9)
    assert r.iterations == AStar().plan(Problem(grid, (0, 0, 0), (11, 11, 5))).iterations  # the same search
    assert planner._heap.shape[0] // 3 > 27


def test_a_path_longer_than_the_path_buffer_grows_it_and_each_query_gets_its_own_array():
    # a serpentine corridor: the only path visits every free voxel, more than the buffer holds
    occ = np.ones((1, 9, 80), np.uint8)
    occ[0, ::2, :] = 0
    for r in range(1, 9, 2):
        occ[0, r, 79 if r % 4 == 1 else 0] = 0
    grid = VoxelGrid(occ, 1.0)
    planner = AStar()
    planner._path = np.empty(16, np.int64)
    goal = (79, 8, 0)
    code, _exp, cost, path = planner.search(grid, (0, 0, 0), goal)
    assert code == KernelCode.OK and len(path) == int(occ.size - occ.sum()) > 16
    assert cost == pytest.approx(dijkstra_python(occ, (0, 0, 0), goal), abs=1e-9)
    xyz = grid.padded.unravel(path)
    assert tuple(xyz[0]) == (0, 0, 0) and tuple(xyz[-1]) == goal
    assert np.all(np.abs(np.diff(xyz, axis=0)).sum(axis=1) == 1)  # unit steps along the corridor
    _c, _e, _cost, short = planner.search(grid, (7, 0, 0), (3, 0, 0))
    assert [tuple(v) for v in grid.padded.unravel(short)] == [(7, 0, 0), (6, 0, 0), (5, 0, 0), (4, 0, 0), (3, 0, 0)]
    assert np.array_equal(grid.padded.unravel(path), xyz)  # the second query did not write into the first's array


def test_packed_state_words_survive_the_generation_wrap():
    occ = np.zeros((2, 6, 6), np.uint8)
    occ[:, 1:5, 3] = 1
    grid = VoxelGrid(occ, 1.0)
    planner = AStar()
    want = dijkstra_python(occ, (0, 0, 0), (5, 5, 1))
    buf = planner.buffers(grid)
    buf.gen = 2**26 - 3  # 64 gen + 63 must stay below 2**32 - 1: the stamps restart after the next queries
    for _ in range(4):
        assert planner.plan(Problem(grid, (0, 0, 0), (5, 5, 1))).length_m == pytest.approx(want, abs=1e-9)
    assert buf.gen < 10
