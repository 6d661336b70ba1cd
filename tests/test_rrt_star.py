"""RRT*: segment checks against the closed-box reference, spatial-hash nearest queries,
anytime trace, voxel delivery, solving and cost against the heapq Dijkstra of
tests/reference.py, determinism, budgets and config errors."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from naive_motion import dijkstra_cost, pitch_moves
from naive_planners import corner_touching_pockets, random_blocks, random_city, random_free_voxel
from reference import path_is_legal, path_length_cells, segment_blocked_ref, shortest_path
from uavfire.config import CONF_DIR
from uavfire.errors import ConfigError
from uavfire.grid import VoxelGrid
from uavfire.motion import move_set
from uavfire.planners import make_planner
from uavfire.planners.rrt_star import (
    RRTStar, RRTStarConfig, _choose_parent, _informed_sample, _near_set, _nearest, _segment_free, converge_iteration,
    grid_facts, informed_frame, kf_gamma, sampling_band,
)
from uavfire.problem import Problem, Status

NOCHAIN = np.empty(0, np.int64)


def seg_free(grid, p0, p1):
    pg = grid.padded
    return _segment_free(pg.occ, pg.px, pg.py, *map(float, p0), *map(float, p1), NOCHAIN)


def test_segment_through_an_edge_between_blocked_voxels_is_blocked():
    occ = np.zeros((1, 2, 2), np.uint8)
    occ[0, 0, 1] = 1  # voxel (1, 0): the diagonal (0,0) -> (1,1) cuts its corner
    grid = VoxelGrid(occ)
    assert not seg_free(grid, (0.5, 0.5, 0.5), (1.5, 1.5, 0.5))
    assert seg_free(grid, (0.5, 0.5, 0.5), (0.5, 1.5, 0.5))
    occ3 = np.zeros((2, 2, 2), np.uint8)
    occ3[1, 0, 1] = 1  # touches the 3-axis diagonal only at its centre corner
    assert not seg_free(VoxelGrid(occ3), (0.5, 0.5, 0.5), (1.5, 1.5, 1.5))
    assert seg_free(VoxelGrid(np.zeros((2, 2, 2), np.uint8)), (0.5, 0.5, 0.5), (1.5, 1.5, 1.5))


def test_segment_along_a_face_of_a_blocked_voxel_is_blocked():
    occ = np.zeros((1, 3, 3), np.uint8)
    occ[0, 0, 1] = 1
    grid = VoxelGrid(occ)
    assert not seg_free(grid, (0.5, 1.0, 0.5), (2.5, 1.0, 0.5))  # grazes y = 1, the block's face
    assert seg_free(grid, (0.5, 1.25, 0.5), (2.5, 1.25, 0.5))


lattice = st.integers(0, 24).map(lambda k: k / 4.0)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 1000), lattice, lattice, lattice, lattice, lattice, lattice)
def test_segment_check_matches_closed_box_reference(seed, x0, y0, z0, x1, y1, z1):
    occ = (np.random.default_rng(seed).random((5, 6, 6)) < 0.15).astype(np.uint8)
    grid = VoxelGrid(occ)
    p0 = (x0, y0, min(z0, 5.0))
    p1 = (x1, y1, min(z1, 5.0))
    assert seg_free(grid, p0, p1) == (not segment_blocked_ref(occ, p0, p1))


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 60), st.floats(0.6, 9.0), st.booleans())
def test_spatial_hash_nearest_matches_brute_force(seed, n, bs, clustered):
    rng = np.random.default_rng(seed)
    dims = np.array([23.0, 17.0, 9.0])
    # clustered: a young tree in one corner, queried from everywhere (rings before the
    # occupied-bucket box are skipped, rings beyond it clipped)
    pos = rng.random((n, 3)) * (dims * 0.3 if clustered else dims)
    nb = [max(1, math.ceil(d / bs)) for d in dims]
    bhead = np.full(nb[0] * nb[1] * nb[2], -1, np.int64)
    bnext = np.full(n, -1, np.int64)
    bbox = np.array([10**9] * 3 + [-1] * 3, np.int64)
    for k in range(n):
        b = [min(int(pos[k, a] / bs), nb[a] - 1) for a in range(3)]
        i = b[0] + nb[0] * (b[1] + nb[1] * b[2])
        bnext[k] = bhead[i]
        bhead[i] = k
        bbox[:3] = np.minimum(bbox[:3], b)
        bbox[3:] = np.maximum(bbox[3:], b)
    for q in rng.random((10, 3)) * dims:
        j, d = _nearest(pos, bhead, bnext, nb[0], nb[1], nb[2], bs, q[0], q[1], q[2], bbox)
        dd = np.sqrt(((pos - q) ** 2).sum(axis=1))
        assert d == pytest.approx(dd.min(), abs=1e-12)
        assert dd[j] == pytest.approx(d, abs=1e-12)



def hash_of(pos, dims, bs):
    """Bucket lists of ``pos`` (newest first), built here by hand, and the occupied-bucket box."""
    nb = [max(1, math.ceil(d / bs)) for d in dims]
    bhead = np.full(nb[0] * nb[1] * nb[2], -1, np.int64)
    bnext = np.full(len(pos), -1, np.int64)
    bbox = np.array([10**9] * 3 + [-1] * 3, np.int64)
    for k in range(len(pos)):
        b = [min(int(pos[k, a] / bs), nb[a] - 1) for a in range(3)]
        i = b[0] + nb[0] * (b[1] + nb[1] * b[2])
        bnext[k] = bhead[i]
        bhead[i] = k
        bbox[:3] = np.minimum(bbox[:3], b)
        bbox[3:] = np.maximum(bbox[3:], b)
    return nb, bhead, bnext, bbox


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 80), st.floats(0.6, 9.0), st.floats(0.3, 8.0), st.booleans())
def test_near_set_is_every_node_within_the_radius(seed, n, bs, r, on_node):
    """The near query skips buckets beyond the radius, never a node within it."""
    rng = np.random.default_rng(seed)
    dims = np.array([23.0, 17.0, 9.0])
    pos = np.floor(rng.random((n, 3)) * dims) + 0.5  # voxel centres: distances hit r exactly
    nb, bhead, bnext, _ = hash_of(pos, dims, bs)
    q = pos[0] if on_node else np.floor(rng.random(3) * dims) + 0.5
    ni = int(rng.integers(n))
    idx, dist, ok = np.empty(n, np.int64), np.empty(n), np.ones(n, np.uint8)
    cnt, dup = _near_set(pos, bhead, bnext, nb[0], nb[1], nb[2], bs, *q, r, ni, idx, dist, ok)
    d = np.sqrt(((pos - q) ** 2).sum(axis=1))
    want = {j for j in range(n) if d[j] ** 2 <= r * r and j != ni}
    assert sorted(idx[:cnt]) == sorted(want)
    assert np.allclose(dist[:cnt], d[idx[:cnt]])
    assert not ok[:cnt].any()
    assert dup == bool((d < 1e-6).any())


def turn_ok_ref(hx, hy, ex, ey, max_yaw_deg):
    """The yaw rule in words: no heading yet, a vertical edge, or a turn of at most the limit."""
    if hx == 0.0 and hy == 0.0 or ex * ex + ey * ey < 1e-18:
        return True
    c = (hx * ex + hy * ey) / math.hypot(ex, ey)
    return math.degrees(math.acos(max(-1.0, min(1.0, c)))) <= max_yaw_deg + 1e-6


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 10_000), st.integers(0, 40), st.sampled_from([30.0, 90.0, 180.0]), st.booleans())
def test_parent_choice_is_the_sequential_walk(seed, n, max_yaw_deg, ties):
    """Cheapest-first tries give the parent of the plain walk over the near set (the nearest
    node first, then any cheaper by more than 1e-12 whose turn and segment are legal),
    near ties (costs 1e-13 apart) included."""
    rng = np.random.default_rng(seed)
    occ = (rng.random((6, 10, 10)) < 0.12).astype(np.uint8)
    grid = VoxelGrid(occ)
    pg = grid.padded
    pts = np.floor(rng.random((n + 1, 3)) * [10, 10, 6]) + 0.5
    x = np.floor(rng.random(3) * [10, 10, 6]) + 0.5
    d = np.sqrt(((pts - x) ** 2).sum(axis=1))
    if ties:  # costs through the candidates: a few values, each shared up to 1e-13
        cost = 20.0 + rng.integers(0, 3, n + 1) - d + rng.integers(-1, 2, n + 1) * 1e-13
    else:
        cost = rng.random(n + 1) * 5.0
    ang = rng.random(n + 1) * 2 * math.pi
    head = np.column_stack([np.cos(ang), np.sin(ang)])
    head[rng.random(n + 1) < 0.2] = 0.0  # no heading yet
    ni = 0
    near = np.arange(1, n + 1)
    cos_yaw = -2.0 if max_yaw_deg >= 180.0 else math.cos(math.radians(max_yaw_deg)) - 1e-9

    def legal(j):
        return (turn_ok_ref(head[j, 0], head[j, 1], x[0] - pts[j, 0], x[1] - pts[j, 1], max_yaw_deg)
                and not segment_blocked_ref(occ, pts[j], x))

    c_ni = cost[ni] + d[ni]
    par, cmin = (ni, c_ni) if turn_ok_ref(head[ni, 0], head[ni, 1], x[0] - pts[ni, 0], x[1] - pts[ni, 1],
                                          max_yaw_deg) else (-1, math.inf)
    for j in near:
        c = cost[j] + d[j]
        if c < cmin - 1e-12 and legal(j):
            par, cmin = j, c
    m = max(n, 1)
    got = _choose_parent(pg.occ, pg.px, pg.py, pts, cost, head, ni, c_ni, near.astype(np.int64), d[near].copy(),
                         np.zeros(m, np.uint8), np.empty(m), np.empty(m, np.uint8), n, *x, False, 0.0, True,
                         0.0, 0.0, 0.0, 0.0, 0.0, cos_yaw, NOCHAIN)
    assert got[0] == par
    assert got[1] == cmin

def assert_delivered(grid, p, r, opt_cells):
    """A solved query: a legal voxel path from start to goal whose reported length is its
    own and no shorter than the reference optimum (every legal path is at least that)."""
    assert r.ok, f"{r.status}: {r.message}"
    assert path_is_legal(grid.occ, r.path)
    assert tuple(r.path[0]) == p.start and tuple(r.path[-1]) == p.goal
    assert r.length_m == pytest.approx(grid.cell_m * path_length_cells(r.path), rel=1e-12, abs=1e-12)
    assert r.length_m >= grid.cell_m * opt_cells - 1e-9
    finite = r.trace[np.isfinite(r.trace)]
    assert len(finite) > 0 and np.all(np.diff(finite) <= 0)  # the best cost never increases
    # the continuous cost: no shorter than the straight line; the grid optimum's polyline
    # through voxel centres is itself a collision-free continuous path
    straight = grid.cell_m * math.dist(p.start, p.goal)
    assert straight - 1e-9 <= r.trace[-1]
    assert r.converge_iter == converge_iteration(r.trace) <= r.iterations


def test_best_cost_never_increases_and_approaches_the_optimum_on_open_grid():
    grid = VoxelGrid(np.zeros((8, 24, 24), np.uint8), cell_m=5.0)
    p = Problem(grid, (1, 1, 1), (22, 19, 6))
    r = RRTStar(max_iterations=6000, time_budget_s=60.0).plan(p)
    opt_cells, _ = shortest_path(grid.occ, p.start, p.goal)
    assert r.iterations == 6000 and len(r.trace) == 6000
    assert_delivered(grid, p, r, opt_cells)
    # in open space the continuous optimum is the straight line, below the grid optimum
    assert r.trace[-1] <= 1.01 * grid.cell_m * math.dist(p.start, p.goal)
    assert r.length_m <= 1.10 * grid.cell_m * opt_cells


#: the random cities' seeds: every one was measured (RRT* is deterministic per problem)
CITY_SEEDS = st.integers(0, 1299)
#: RRT*'s iteration budget there (the clock is out of play): the hardest seed's first
#: solution came at iteration 1132 (99.9 % of them by 795), so this is 5x what any seed needs
CITY_ITERATIONS = 6000
#: bounds on the voxel length and the continuous cost over the reference grid optimum
#: (measured worst 1.121 and 1.015; the continuous optimum is at most the grid optimum, whose
#: polyline through voxel centres is collision-free, so RRT* converges below 1)
CITY_LENGTH_RATIO = 1.15
CITY_TRACE_RATIO = 1.05


@settings(max_examples=15, deadline=None)
@given(CITY_SEEDS)
def test_solves_reachable_random_cities_near_the_optimum(seed):
    """Whenever the reference finds a path, RRT* must deliver one within the budget:
    ``timeout`` is a failure here. RRT* is only probabilistically complete (no
    finite-budget guarantee), so the seeds are those measured, each solved well inside
    the budget: a timeout means the planner changed, not bad luck."""
    occ = random_city(seed, nx=16, ny=16, nz=6, boxes=10)
    rng = np.random.default_rng(seed)
    grid = VoxelGrid(occ, cell_m=5.0)
    p = Problem(grid, random_free_voxel(occ, rng), random_free_voxel(occ, rng))
    opt_cells, _ = shortest_path(occ, p.start, p.goal)
    planner = RRTStar(max_iterations=CITY_ITERATIONS, step_cells=3.0, time_budget_s=60.0)
    r = planner.plan(p)
    if not np.isfinite(opt_cells):
        assert r.status is Status.UNREACHABLE and r.iterations == 0
        return
    assert_delivered(grid, p, r, opt_cells)
    assert r.length_m <= CITY_LENGTH_RATIO * grid.cell_m * opt_cells + 1e-9
    assert r.trace[-1] <= CITY_TRACE_RATIO * grid.cell_m * opt_cells + 1e-9
    again = planner.plan(p)
    assert np.array_equal(again.path, r.path) and np.array_equal(again.trace, r.trace)


@pytest.mark.parametrize("occ, s, g", corner_touching_pockets())
def test_pockets_touching_at_an_edge_or_corner_are_unreachable(occ, s, g):
    assert shortest_path(occ, s, g)[1] is None
    r = RRTStar().plan(Problem(VoxelGrid(occ), s, g))
    assert r.status is Status.UNREACHABLE and r.iterations == 0 and len(r.path) == 0


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 999))
def test_unreachable_exactly_when_the_reference_finds_no_path(seed):
    """On dense random blocks (narrow passages everywhere; seeds 0..999 measured: 68
    unreachable pairs, every reachable one's first solution by iteration 1548 of
    CITY_ITERATIONS): ``unreachable`` iff the reference finds no path, and every
    reachable goal is reached."""
    occ, s, g = random_blocks(seed)
    opt_cells, _ = shortest_path(occ, s, g)
    p = Problem(VoxelGrid(occ, cell_m=5.0), s, g)
    r = RRTStar(max_iterations=CITY_ITERATIONS, step_cells=3.0, time_budget_s=60.0).plan(p)
    if not np.isfinite(opt_cells):
        assert r.status is Status.UNREACHABLE and r.iterations == 0
        return
    assert_delivered(p.grid, p, r, opt_cells)


def test_budgets_end_the_search():
    occ = np.zeros((3, 30, 30), np.uint8)
    occ[:, 10:20, 14] = 1
    grid = VoxelGrid(occ, cell_m=5.0)
    p = Problem(grid, (2, 15, 1), (27, 15, 1))
    r = RRTStar(max_iterations=1, time_budget_s=10.0).plan(p)
    assert r.status is Status.TIMEOUT and r.iterations == 1 and "iteration budget" in r.message
    r = RRTStar(max_iterations=10**6, time_budget_s=1e-6, connect=False).plan(p)
    assert r.iterations == RRTStar.chunk and r.iterations < 10**6  # one chunk, then the clock stops it
    # RRT-Connect: at most one chunk of cost-bounded samples; the clock, read when the trees
    # met or the chunk ended, leaves nothing for the refinement
    r = RRTStar(max_iterations=10**6, time_budget_s=1e-6).plan(p)
    assert 1 <= r.iterations <= RRTStar.bound_chunk and "stopped by time" in r.message


def test_unreachable_and_bad_problem():
    occ = np.zeros((3, 5, 5), np.uint8)
    occ[:, :, 2] = 1
    grid = VoxelGrid(occ)
    assert RRTStar().plan(Problem(grid, (0, 0, 0), (4, 4, 2))).status is Status.UNREACHABLE
    assert RRTStar().plan(Problem(grid, (2, 0, 0), (4, 4, 2))).status is Status.INVALID_INPUT


def test_converge_iteration_and_gamma():
    assert converge_iteration(np.array([np.inf, 10.0, 5.0, 5.004, 5.0])) == 2
    assert converge_iteration(np.array([np.inf, np.inf])) == 2
    assert converge_iteration(np.array([3.0, 3.0])) == 0
    # gamma* = 2 (4/3)^(1/3) (mu / (4 pi / 3))^(1/3); for mu = 4 pi / 3 it is 2 (4/3)^(1/3)
    assert kf_gamma(4.0 / 3.0 * math.pi, 1.0) == pytest.approx(2.0 * (4.0 / 3.0) ** (1.0 / 3.0))


@pytest.mark.parametrize(
    "kw, key",
    [
        (dict(time_budget_s=0.0), "planner.time_budget_s"),
        (dict(time_budget_s=-1.0), "planner.time_budget_s"),
        (dict(time_budget_s=float("nan")), "planner.time_budget_s"),
        (dict(max_iterations=0), "planner.max_iterations"),
        (dict(goal_bias=1.0), "planner.goal_bias"),
        (dict(step_cells=0.0), "planner.step_cells"),
        (dict(gamma_factor=float("nan")), "planner.gamma_factor"),
        (dict(seed=-3), "planner.seed"),
    ],
)
def test_bad_config_names_key_and_value(kw, key):
    with pytest.raises(ConfigError) as e:
        RRTStarConfig(**kw)
    assert str(e.value).startswith(f"{key}={kw[key.split('.')[1]]!r}")


def test_yaml_builds_the_planner():
    y = OmegaConf.load(CONF_DIR / "planner" / "rrt_star.yaml")
    assert list(y.pop("defaults")) == ["rrt_star_schema"]
    assert isinstance(make_planner(OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(RRTStarConfig), y))),
                      RRTStar)


def assert_legal_segments(occ, path, start, goal, top, max_pitch_deg=30.0, max_yaw=90.0):
    """Every consecutive pair of ``path`` is a legal straight segment of ``pitch_limited``:
    the centre-to-centre segment touches no blocked voxel's closed box (the slab test of
    tests/reference.py) and climbs within the limit, or is a pure vertical in the take-off
    column (up to layer ``top``) or the goal's column; and every turn between the
    horizontal headings of consecutive non-vertical segments (verticals skipped) is
    within the yaw limit (eq. 14), computed here from the headings directly."""
    path = [tuple(int(c) for c in v) for v in path]
    heads = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(path, path[1:]) if (b[0], b[1]) != (a[0], a[1])]
    for (ux, uy), (vx, vy) in zip(heads, heads[1:]):
        cos = (ux * vx + uy * vy) / (math.hypot(ux, uy) * math.hypot(vx, vy))
        turn = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
        assert turn <= max_yaw + 1e-9, f"turn of {turn:.2f} deg > {max_yaw} deg"
    for a, b in zip(path, path[1:]):
        assert a != b
        pa = (a[0] + 0.5, a[1] + 0.5, a[2] + 0.5)
        pb = (b[0] + 0.5, b[1] + 0.5, b[2] + 0.5)
        assert not segment_blocked_ref(occ, pa, pb), f"segment {a} -> {b} touches a blocked voxel"
        h = math.hypot(b[0] - a[0], b[1] - a[1])
        if h == 0:
            in_start = a[:2] == tuple(start[:2]) and max(a[2], b[2]) <= top
            assert in_start or a[:2] == tuple(goal[:2]), f"vertical segment {a} -> {b} outside the exempt columns"
        else:
            pitch = math.degrees(math.atan2(abs(b[2] - a[2]), h))
            assert pitch <= max_pitch_deg + 1e-9, f"segment {a} -> {b} climbs at {pitch:.2f} deg"


def shaft_city(seed):
    """A random 16 x 16 x 6 city with the start on the ground under a take-off shaft."""
    occ = random_city(seed, nx=16, ny=16, nz=6, boxes=10)
    rng = np.random.default_rng(seed)
    start = random_free_voxel(occ, rng)
    start = (start[0], start[1], 0)
    top = int(rng.integers(1, occ.shape[0]))
    occ[: top + 1, start[1], start[0]] = 0
    return occ, start, random_free_voxel(occ, rng), top


@settings(max_examples=15, deadline=None)
@given(CITY_SEEDS)
def test_pitch_limited_paths_are_legal_segments(seed):
    """On ``pitch_limited`` (30 deg) every edge of the delivered path is a legal straight
    segment (pitch, exempt verticals, swept voxels free), from start to goal, with the
    reported length; never shorter than the move graph's Dijkstra over straight
    segments allows (the continuous optimum is at most that graph's optimum, so only
    legality and the straight-line bound are asserted) and the search is deterministic."""
    occ, start, goal, top = shaft_city(seed)
    ms = move_set("pitch_limited", 30.0, 2)
    grid = VoxelGrid(occ, cell_m=5.0)
    p = Problem(grid, start, goal, motion=ms, takeoff_top_z=top)
    planner = RRTStar(max_iterations=CITY_ITERATIONS, step_cells=3.0, time_budget_s=60.0)
    r = planner.plan(p)
    ref = dijkstra_cost(occ, start, goal, pitch_moves(30.0, 2), "columns", top)
    if not r.ok:
        assert r.status in (Status.UNREACHABLE, Status.TIMEOUT) and len(r.path) == 0
        assert not np.isfinite(ref) or r.status is Status.TIMEOUT
        return
    assert tuple(r.path[0]) == start and tuple(r.path[-1]) == goal
    assert_legal_segments(occ, r.path, start, goal, top)
    assert r.length_m == pytest.approx(grid.cell_m * path_length_cells(r.path), rel=1e-12)
    # the shortcut pass only ever shortens the tree's best path
    assert r.length_m <= r.trace[-1] * (1 + 1e-9)
    assert r.length_m >= grid.cell_m * math.dist(start, goal) - 1e-9
    again = planner.plan(p)
    assert np.array_equal(again.path, r.path)


def test_pitch_limited_solves_what_the_move_graph_reaches():
    """Over fixed seeds, RRT* on ``pitch_limited`` solves every problem the move graph's
    Dijkstra reaches (measured on seeds 0..39 with this budget) and is within 15 % of
    that graph's optimum on average (straight segments may beat it)."""
    solved = reach = 0
    ratios = []
    for seed in range(40):
        occ, start, goal, top = shaft_city(seed)
        ref = dijkstra_cost(occ, start, goal, pitch_moves(30.0, 2), "columns", top)
        if not np.isfinite(ref):
            continue
        reach += 1
        grid = VoxelGrid(occ, cell_m=5.0)
        p = Problem(grid, start, goal, motion=move_set("pitch_limited", 30.0, 2), takeoff_top_z=top)
        r = RRTStar(max_iterations=CITY_ITERATIONS, step_cells=3.0, time_budget_s=60.0).plan(p)
        if r.ok:
            solved += 1
            assert_legal_segments(occ, r.path, start, goal, top)
            ratios.append(r.length_m / (grid.cell_m * ref))
    assert reach > 20 and solved == reach
    assert np.mean(ratios) <= 1.15


# -- anytime: early stop, informed sampling, band, trace clock ------------------------


def test_early_stop_triggers_once_the_cost_stalls():
    """With a convergence window the search stops before its cap once the best cost fell
    by at most converge_rtol over that many iterations; without one it runs to the cap."""
    grid = VoxelGrid(np.zeros((8, 24, 24), np.uint8), cell_m=5.0)
    p = Problem(grid, (1, 1, 1), (22, 19, 6))
    r = RRTStar(max_iterations=200_000, time_budget_s=600.0, converge_window=500, converge_rtol=1e-3).plan(p)
    assert r.ok and r.iterations < 200_000 and "converged" in r.message
    t = r.trace
    assert t[-1 - 500] - t[-1] <= 1e-3 * t[-1] + 1e-12
    full = RRTStar(max_iterations=3000, time_budget_s=600.0, converge_window=0).plan(p)
    assert full.iterations == 3000 and "iterations" in full.message


def test_trace_clock_is_monotone_and_within_the_query():
    grid = VoxelGrid(np.zeros((8, 24, 24), np.uint8), cell_m=5.0)
    p = Problem(grid, (1, 1, 1), (22, 19, 6))
    r = RRTStar(max_iterations=5000, time_budget_s=600.0, converge_window=0).plan(p)
    assert len(r.trace_s) == len(r.trace) == r.iterations
    assert np.all(np.diff(r.trace_s) >= 0) and 0 <= r.trace_s[0] and r.trace_s[-1] <= r.runtime_s


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.floats(1.0, 4.0), st.booleans())
@example(870, 2.0, False)  # found by random draws: 64 rejections (the fallback once left the set)
@example(4114, 4.0, False)
def test_informed_samples_lie_in_the_prolate_spheroid_and_the_box(seed, stretch, small_box):
    """Every sample of the informed sampler is inside the informed set (|x - s| + |x - g|
    <= c_best) and inside the sampling box, in both of its modes (ellipsoid smaller than
    the box, or not)."""
    rng = np.random.default_rng(seed)
    nx, ny = (30.0, 20.0) if small_box else (400.0, 300.0)
    zlo, zhi = 2.0, 9.0
    s = np.array([rng.uniform(0, nx), rng.uniform(0, ny), rng.uniform(zlo, zhi)])
    g = np.array([rng.uniform(0, nx), rng.uniform(0, ny), rng.uniform(zlo, zhi)])
    cmin, rot = informed_frame(s, g)
    assert np.allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    best = max(cmin, 1e-3) * stretch
    state = np.array([seed + 1], np.uint64)
    c = 0.5 * (s + g)
    for _ in range(200):
        x = np.array(_informed_sample(state, best, cmin, *c, rot, *s, *g, nx, ny, zlo, zhi))
        assert 0 <= x[0] < nx and 0 <= x[1] < ny and zlo <= x[2] < zhi
        assert np.linalg.norm(x - s) + np.linalg.norm(x - g) <= best + 1e-9


def test_sampling_band_is_the_free_layers_above_the_takeoff_top():
    occ = np.full((10, 6, 6), 2, np.uint8)
    occ[3:8] = 0
    occ[:4, 1, 1] = 0  # the take-off shaft
    grid = VoxelGrid(occ)
    assert sampling_band(Problem(grid, (1, 1, 0), (4, 4, 5), takeoff_top_z=3)) == (3.0, 8.0)
    assert sampling_band(Problem(grid, (1, 1, 0), (4, 4, 5))) == (0.0, 8.0)


@pytest.mark.parametrize("seed", range(5))
def test_grid_facts_count_the_free_voxels_and_the_top_free_layer(seed):
    """Counted a layer at a time (no whole-grid mask): the same as the mask's count and
    its highest non-empty layer; a grid with no free voxel reports its top layer."""
    occ, _s, _g = random_blocks(seed, shape=(7, 5, 9), density=0.3 + 0.1 * seed)
    occ[5 + seed % 2:] = 2 * (seed % 2)  # free layers on top, or none there
    free = occ == 0
    layers = np.flatnonzero(free.reshape(occ.shape[0], -1).any(axis=1))
    assert grid_facts(VoxelGrid(occ)) == (float(free.sum()), int(layers[-1]))
    assert grid_facts(VoxelGrid(np.ones((3, 2, 2), np.uint8))) == (0.0, 2)


@pytest.mark.parametrize("kw, key", [
    (dict(time_budget_s=float("inf")), "planner.time_budget_s"),
    (dict(converge_window=-1), "planner.converge_window"),
    (dict(converge_rtol=-0.1), "planner.converge_rtol"),
    (dict(converge_rtol=float("nan")), "planner.converge_rtol"),
])
def test_bad_anytime_config_names_key_and_value(kw, key):
    with pytest.raises(ConfigError) as e:
        RRTStarConfig(**kw)
    assert str(e.value).startswith(f"{key}={kw[key.split('.')[1]]!r}")


def test_anytime_planners_share_one_default_budget():
    from uavfire.planners.apf import APFConfig
    from uavfire.planners.common import ANYTIME_TIME_BUDGET_S
    assert RRTStarConfig().time_budget_s == APFConfig().time_budget_s == ANYTIME_TIME_BUDGET_S
    for name in ("rrt_star", "apf"):
        assert OmegaConf.load(CONF_DIR / "planner" / f"{name}.yaml").time_budget_s == ANYTIME_TIME_BUDGET_S


# -- first solution by RRT-Connect; the leg_traces rows --------------------------------


def test_connect_finds_the_first_solution_sooner_on_a_wide_city():
    """Start and goal 20 cells apart behind a wall in a 240 x 240 city (the large city's
    failure mode: a tree grown toward uniform samples of the whole box reaches a nearby
    goal late and by a detour). The cost-bounded RRT-Connect finds its first solution in
    fewer iterations, and after the same iteration budget its path is legal and within
    10 % of the grid optimum (26-connected Dijkstra: any-angle segments may beat it)."""
    occ = np.zeros((10, 240, 240), np.uint8)
    occ[:8, 100:141, 120] = 1
    grid = VoxelGrid(occ, cell_m=5.0)
    p = Problem(grid, (110, 120, 1), (130, 120, 1))
    opt = grid.cell_m * shortest_path(occ, p.start, p.goal)[0]
    first = {}
    # 8,000 iterations: within 2.5 % of the optimum either way (20,000 took 6x the time for the same path)
    for connect in (True, False):
        r = RRTStar(max_iterations=8_000, time_budget_s=600.0, converge_window=0, connect=connect).plan(p)
        assert r.ok and path_is_legal(occ, r.path)
        first[connect] = int(np.argmax(np.isfinite(r.trace)))
        if connect:
            assert r.length_m <= 1.10 * opt
            assert r.iterations == 8_000  # the two phases share the iteration cap
    assert first[True] < first[False]


@settings(max_examples=10, deadline=None)
@given(CITY_SEEDS)
def test_connect_joins_legal_paths_on_pitch_and_yaw_limited_cities(seed):
    """The trees of RRT-Connect meet only where the joined path keeps every limit: with a
    tight yaw limit (60 deg) and no refinement budget (the first solution, shortcut, is
    what is delivered) every segment is legal, turns included."""
    occ, start, goal, top = shaft_city(seed)
    grid = VoxelGrid(occ, cell_m=5.0)
    from uavfire.uav import UAVSpec

    p = Problem(grid, start, goal, uav=UAVSpec(max_yaw_deg=60.0), motion=move_set("pitch_limited", 30.0, 2),
                takeoff_top_z=top)
    r = RRTStar(max_iterations=CITY_ITERATIONS, step_cells=3.0, time_budget_s=60.0, converge_window=1).plan(p)
    if r.ok:
        assert_legal_segments(occ, r.path, start, goal, top, max_yaw=60.0)


def trace_points_ref(trace):
    """Indices kept by the leg_traces table, by a plain loop: each strict fall of the best
    cost (the first finite value included) and the last entry."""
    out, prev = [], math.inf
    for i, c in enumerate(trace):
        if c < prev or i == len(trace) - 1:
            out.append(i)
        prev = c
    return out


@settings(max_examples=100, deadline=None)
@given(st.lists(st.sampled_from([math.inf, 9.0, 7.5, 7.5, 7.0, 3.0]), min_size=1, max_size=40))
def test_trace_points_keep_every_change_and_the_last(values):
    from uavfire.mission import trace_points

    trace = np.array(sorted(values, reverse=True))  # a best-cost trace never rises
    idx = trace_points(trace, np.arange(trace.size) * 0.1)
    assert idx.tolist() == trace_points_ref(trace)
    # the kept rows are the whole step function: the cost at any iteration is the last kept
    # one's (inf before the first)
    for i in range(trace.size):
        before = idx[idx <= i]
        assert (trace[before[-1]] if before.size else math.inf) == trace[i]
    assert trace_points(trace, np.zeros(0)).size == 0  # a trace without its clock (APF's walk): no rows


def test_leg_traces_rows_of_a_mission():
    """run_mission with RRT* appends each leg's thinned trace; A* appends nothing."""
    from uavfire.fleet import FleetConfig
    from uavfire.mission import Airspace, run_mission
    from uavfire.planners.astar import AStar
    from uavfire.uav import UAVSpec

    grid = VoxelGrid(np.zeros((8, 40, 40), np.uint8), cell_m=5.0)  # open air: eq. 12 holds anywhere
    uav = UAVSpec()
    air = Airspace(grid, grid, (2, 2, 0), FleetConfig(smooth=False), uav, band_m=None,
                   motion=move_set("pitch_limited", uav.max_pitch_deg, 2))
    info = {"a": math.nan, "b": math.nan, "fleet_method": "resolve"}
    traces = []
    planner = RRTStar(max_iterations=4000, time_budget_s=600.0, converge_window=0)
    row, legs, _ = run_mission(air.fresh(), planner, 7, 0.0, (35, 30, 4), info, traces=traces)
    assert row["status"] == "ok" and len(traces) == len(legs) == 2
    for lg, t in zip(legs, traces):
        assert list(t) == ["fire_id", "uav", "iteration", "elapsed_s", "cost_m"]
        t = pd.DataFrame(t)
        assert (t["fire_id"] == 7).all() and (t["uav"] == lg["uav"]).all()
        assert t["iteration"].is_monotonic_increasing and t["iteration"].iloc[-1] == lg["iterations"] == 4000
        assert t["elapsed_s"].is_monotonic_increasing and (t["elapsed_s"] > 0).all()
        c = t["cost_m"].to_numpy()
        assert np.isfinite(c).all() and np.all(np.diff(c[:-1]) < 0) and (len(c) < 2 or c[-1] <= c[-2])
        # the tree's best cost bounds the delivered (shortcut) path
        assert lg["initial_length_m"] <= c[-1] * (1 + 1e-9)
    none = []
    run_mission(air.fresh(), AStar(), 7, 0.0, (35, 30, 4), info, traces=none)
    assert none == []


def test_other_uavs_stations_are_obstacles_and_passing_flights_are_not():
    """A station held after arrival (the reservation of a flight's last point until its hold
    ends) blocks its voxels and their 26 neighbours for RRT*; the voxels the flight only
    passed through do not; the path found keeps clear of the station (no voxel it sweeps is
    within one voxel of a held one, checked here by the tests' own segment sampling)."""
    from uavfire.fleet import Reservations
    from uavfire.planners.rrt_star import held_voxels

    grid = VoxelGrid(np.zeros((6, 30, 30), np.uint8), cell_m=5.0)
    res = Reservations(grid, radius_m=9.0)
    o = res.new_owner("first")
    # the first UAV flies from (2, 15) to the station (20, 15) at z = 3, then holds it 600 s
    pts = (np.array([[2, 15, 3], [20, 15, 3]], np.float64) + 0.5) * grid.cell_m
    res.insert(pts, np.array([0.0, 4.0]), o, hold_end_s=604.0)
    p = Problem(grid, (2, 20, 3), (26, 15, 3), reservations=res, t0_s=1.0)
    blk = held_voxels(p, 60.0)
    pg = grid.padded
    held = {tuple(v) for v in pg.unravel(blk)}
    assert (20, 15, 3) in held and (21, 16, 4) in held  # the station and a neighbour of its tube
    assert (5, 15, 3) not in held and (10, 15, 3) not in held  # passed by in seconds: not held
    assert np.all(np.diff(blk) > 0)
    assert held_voxels(Problem(grid, (2, 20, 3), (26, 15, 3), reservations=res, t0_s=700.0), 60.0).size == 0
    assert held_voxels(Problem(grid, (2, 20, 3), (26, 15, 3)), 60.0).size == 0
    r = RRTStar(max_iterations=5000, time_budget_s=600.0, converge_window=0).plan(p)
    assert r.ok
    pts = r.path.astype(float) + 0.5
    for a, b in zip(pts[:-1], pts[1:]):
        for t in np.linspace(0.0, 1.0, 200):
            q = a + t * (b - a)
            assert tuple(np.floor(q).astype(int)) not in held
    # without the reservations the path runs through the station's surroundings
    free = RRTStar(max_iterations=5000, time_budget_s=600.0, converge_window=0).plan(Problem(grid, p.start, p.goal))
    assert free.ok and any(tuple(v) in held for v in free.path)


@settings(max_examples=300, deadline=None)
@given(it=st.integers(0, 10**6), chunk=st.integers(1, 4096), cap=st.integers(1, 2 * 10**6),
       elapsed=st.floats(0.0, 5.0), budget=st.floats(1e-3, 5.0))
def test_chunk_end_cuts_the_last_chunk_to_the_budget(it, chunk, cap, elapsed, budget):
    """A kernel call never passes the iteration cap nor runs more than ``chunk`` iterations; far from
    the budget it runs a whole chunk, near it only what the rest of the budget holds at the rate so far
    (never fewer than MIN_CHUNK), so a leg's overrun is a fraction of a chunk."""
    from uavfire.planners.rrt_star import MIN_CHUNK, chunk_end

    it = min(it, cap - 1)
    end = chunk_end(it, chunk, cap, elapsed, budget)
    assert it < end <= min(it + chunk, cap)
    if it == 0 or elapsed == 0.0:
        assert end == min(it + chunk, cap)  # no rate measured yet: the whole chunk
        return
    rate = it / elapsed
    left = (budget - elapsed) * rate  # iterations the rest of the budget holds
    if left >= chunk:
        assert end == min(it + chunk, cap)
    else:
        assert end - it <= max(MIN_CHUNK, math.floor(left) + 1) or end == cap
        assert end - it >= min(MIN_CHUNK, chunk) or end == cap  # never a call of a few iterations


def test_chunk_end_without_a_clock_budget_runs_whole_chunks():
    from uavfire.planners.rrt_star import chunk_end

    assert chunk_end(4096, 2048, 10**6, 0.5, math.inf) == 6144
    assert chunk_end(4096, 2048, 5000, 0.5, math.inf) == 5000
    # 0.19 s of a 0.2 s budget spent at 20,480 iterations/s: 205 iterations left
    assert chunk_end(3891, 2048, 10**6, 0.19, 0.2) == 3891 + int(0.01 * 3891 / 0.19) + 1
