"""APF: goal on a free grid, failure (not a hang) in a U-shaped trap, the basin-filling
escape, the distance field (dense and hashed) against brute force, the hash table against
a dict, completeness and validity on random cities against the heapq Dijkstra of
tests/reference.py, pitch and yaw by construction against a (voxel, heading) Dijkstra
written out here, dead ends, config errors."""

import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from naive_motion import dijkstra_cost, legal, max_turn_deg, pitch_moves
from naive_planners import corner_touching_pockets, distance_field_ref, random_blocks, random_city, random_free_voxel
from reference import path_is_legal, path_length_cells, shortest_path
from uavfire.config import CONF_DIR
from uavfire.errors import ConfigError
from uavfire.grid import VoxelGrid
from uavfire.motion import move_set
from uavfire.planners import make_planner
from uavfire.metrics import yaw_violations
from uavfire.planners.apf import (APF, APFConfig, HashTable, cached_distances_cells, distance_field_cells,
                                  truncated_distance_cells)
from uavfire.problem import Problem, Status
from uavfire.uav import UAVSpec


def u_trap(depth=20):
    """A cup open away from the goal: the start sits at its bottom, the goal behind it."""
    occ = np.zeros((1, depth + 20, depth + 20), np.uint8)
    lo, hi = 10, 10 + depth
    occ[0, lo:hi, hi] = 1  # bottom of the cup, facing the goal
    occ[0, lo, 10:hi + 1] = 1
    occ[0, hi - 1, 10:hi + 1] = 1
    grid = VoxelGrid(occ, cell_m=5.0)
    mid = (lo + hi) // 2
    return grid, (hi - 2, mid, 0), (hi + 8, mid, 0)


def test_reaches_goal_on_obstacle_free_grid():
    grid = VoxelGrid(np.zeros((8, 25, 25), np.uint8), cell_m=5.0)
    p = Problem(grid, (1, 2, 1), (23, 20, 6))
    r = APF().plan(p)
    assert r.ok and path_is_legal(grid.occ, r.path)
    assert tuple(r.path[0]) == p.start and tuple(r.path[-1]) == p.goal
    opt_cells, _ = shortest_path(grid.occ, p.start, p.goal)
    assert r.length_m == pytest.approx(grid.cell_m * path_length_cells(r.path), rel=1e-12)
    assert grid.cell_m * opt_cells - 1e-9 <= r.length_m <= 1.05 * grid.cell_m * opt_cells
    assert r.iterations == len(r.trace) and r.converge_iter <= r.iterations
    assert "0 local-minimum escapes" in r.message


@pytest.mark.parametrize("kw, why", [(dict(max_iterations=300, time_budget_s=60.0), "iteration budget"),
                                     (dict(max_escapes=10, time_budget_s=60.0), "escape budget"),
                                     (dict(time_budget_s=1e-9), "time budget")])
def test_u_trap_is_reported_as_failure_not_a_loop(kw, why):
    grid, s, g = u_trap()
    assert shortest_path(grid.occ, s, g)[1] is not None  # reachable: APF's failure is its own
    planner = APF(**kw)
    planner.chunk = 128  # so the clock is read during the walk
    t0 = time.perf_counter()
    r = planner.plan(Problem(grid, s, g))
    assert time.perf_counter() - t0 < 5.0
    assert r.status is Status.TIMEOUT and why in r.message
    assert r.iterations <= 300 or why != "iteration budget"
    assert len(r.path) == 0


def test_basin_filling_escapes_the_trap_given_budget():
    grid, s, g = u_trap(depth=10)
    r = APF().plan(Problem(grid, s, g))
    assert r.ok and path_is_legal(grid.occ, r.path)
    assert tuple(r.path[0]) == s and tuple(r.path[-1]) == g
    assert r.length_m >= grid.cell_m * shortest_path(grid.occ, s, g)[0] - 1e-9
    assert "0 local-minimum escapes" not in r.message
    assert len({tuple(v) for v in r.path}) == len(r.path)  # loops were cut


def test_sealed_goal_is_unreachable_at_once():
    occ = np.zeros((5, 9, 9), np.uint8)
    occ[1:4, 3:6, 3:6] = 1
    occ[2, 4, 4] = 0  # a free voxel sealed inside a block
    r = APF().plan(Problem(VoxelGrid(occ), (0, 0, 0), (4, 4, 2)))
    assert r.status is Status.UNREACHABLE and r.iterations == 0


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_distance_field_matches_brute_force(seed):
    occ = random_city(seed, nx=7, ny=6, nz=4, boxes=3, max_side=3)
    grid = VoxelGrid(occ)
    pg = grid.padded
    ref = distance_field_ref(occ)
    free = occ == 0
    for reach in (1, 2, 3, 8):
        f = truncated_distance_cells(grid, reach).reshape(pg.pz, pg.py, pg.px)[1:-1, 1:-1, 1:-1]
        # exact below reach + 1, capped there (beyond the repulsion's influence): a blocked
        # voxel outside the scanned box is at least reach + 1 cells away
        want = np.minimum(ref, reach + 1)
        assert np.allclose(f[free], want[free])
        # the planner's hashed cache: empty at first, then the same values, computed or looked up
        fresh = VoxelGrid(occ)
        assert len(distance_field_cells(fresh, 1, reach)) == 0
        vox = np.argwhere(free)[:, ::-1]  # (x, y, z)
        for _ in range(2):
            got = cached_distances_cells(fresh, vox, 1, reach)
            assert np.allclose(got, want[vox[:, 2], vox[:, 1], vox[:, 0]])
        assert len(distance_field_cells(fresh, 1, reach)) == len(vox)


@settings(max_examples=20, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2**40), st.floats(-1e6, 1e6)), max_size=300))
def test_hash_table_behaves_like_a_dict(items):
    """The kernels' open-addressing table (inserts, overwrites, growth) against a dict."""
    from uavfire.planners.apf import _put

    t = HashTable(2, np.float64)
    ref = {}
    for k, v in items:
        t.reserve(1)
        _put(t.keys, t.vals, t.count, np.int64(k), v)
        ref[k] = v
        assert 2 * len(t) <= t.keys.size
    assert len(t) == len(ref)
    for k, v in ref.items():
        assert t.get(k) == v
    assert t.get(2**41) is None


#: APF's step budget on the 16 x 16 x 6 random cities (seeds 0..1299, all measured): 13x
#: the 1,536 voxels and 34x the most steps any seed needed (584, with the default 10^6
#: budget); the clock is out of play
CITY_STEPS = 20_000


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 1299))
def test_reaches_every_reachable_goal_on_random_cities(seed):
    """Completeness (docs/planners.md "apf": the basin filling is LRTA*'s learning rule,
    so in a finite connected grid the walk reaches the goal): whenever the reference
    finds a path, APF must deliver one, legal, from start to goal, no shorter than the
    optimum and with the length it reports; ``timeout`` here is a failure."""
    occ = random_city(seed, nx=16, ny=16, nz=6, boxes=10)
    rng = np.random.default_rng(seed)
    grid = VoxelGrid(occ, cell_m=5.0)
    p = Problem(grid, random_free_voxel(occ, rng), random_free_voxel(occ, rng))
    opt_cells, _ = shortest_path(occ, p.start, p.goal)
    r = APF(max_iterations=CITY_STEPS, time_budget_s=60.0).plan(p)
    if not np.isfinite(opt_cells):
        assert r.status is Status.UNREACHABLE and r.iterations == 0
        return
    assert r.ok, f"reachable goal not reached: {r.status} {r.message}"
    assert path_is_legal(occ, r.path)
    assert tuple(r.path[0]) == p.start and tuple(r.path[-1]) == p.goal
    assert len({tuple(v) for v in r.path}) == len(r.path)  # loops cut
    assert r.length_m == pytest.approx(grid.cell_m * path_length_cells(r.path), rel=1e-12, abs=1e-12)
    assert r.length_m >= grid.cell_m * opt_cells - 1e-9
    assert r.iterations == len(r.trace) <= CITY_STEPS


def assert_legal_moves(occ, path, moves, start, goal, top, vertical="columns"):
    """Every step of ``path`` is a move of ``moves`` whose swept voxels are free; a pure
    vertical step only in the take-off column (up to layer ``top``) or the goal's column."""
    path = [tuple(int(c) for c in v) for v in path]
    for a, b in zip(path, path[1:]):
        d = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
        assert d in moves, f"step {a} -> {b} is not a move of the set"
        assert legal(occ, a, d), f"step {a} -> {b} sweeps a blocked voxel"
        if d[:2] == (0, 0) and vertical == "columns":
            in_start = a[:2] == tuple(start[:2]) and max(a[2], b[2]) <= top
            assert in_start or a[:2] == tuple(goal[:2]), f"vertical step {a} -> {b} outside the exempt columns"
        else:
            pitch = math.degrees(math.atan2(abs(d[2]), math.hypot(d[0], d[1])))
            assert pitch <= 30.0 + 1e-9, f"step {a} -> {b} climbs at {pitch:.1f} deg"


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 1299))
def test_pitch_limited_steps_are_legal_moves_of_the_set(seed):
    """On ``pitch_limited`` (30 deg, reach 2) every APF step is a legal move of the set
    (pitch within the limit, supercover free, vertical only in the exempt columns),
    and every goal the move graph's Dijkstra reaches is reached. Start on the ground in
    a take-off column cleared up to a random ``takeoff_top_z``."""
    occ = random_city(seed, nx=16, ny=16, nz=6, boxes=10)
    rng = np.random.default_rng(seed)
    start = random_free_voxel(occ, rng)
    start = (start[0], start[1], 0)
    top = int(rng.integers(1, occ.shape[0]))
    occ[: top + 1, start[1], start[0]] = 0  # the take-off shaft
    goal = random_free_voxel(occ, rng)
    ms = move_set("pitch_limited", 30.0, 2)
    moves = pitch_moves(30.0, 2)
    assert moves == {tuple(int(c) for c in d) for d in ms.moves}
    grid = VoxelGrid(occ, cell_m=5.0)
    p = Problem(grid, start, goal, motion=ms, takeoff_top_z=top)
    r = APF(max_iterations=CITY_STEPS, time_budget_s=60.0).plan(p)
    ref = dijkstra_cost(occ, start, goal, moves, "columns", top)
    if not np.isfinite(ref):
        assert not r.ok
        return
    assert r.ok, f"reachable goal not reached: {r.status} {r.message}"
    assert tuple(r.path[0]) == start and tuple(r.path[-1]) == goal
    assert_legal_moves(occ, r.path, moves, start, goal, top)
    assert r.length_m == pytest.approx(grid.cell_m * path_length_cells(r.path), rel=1e-12, abs=1e-12)
    assert r.length_m >= grid.cell_m * ref - 1e-9


def test_pitch_limited_climb_needs_the_exempt_columns():
    """A 1-deep slot where a 26.6 deg climb cannot gain 5 layers: APF climbs the take-off
    column; with the shaft capped at layer 0 and no goal column it cannot, and says so."""
    occ = np.ones((6, 3, 5), np.uint8)
    occ[:, 1, 1:4] = 0
    occ[0:5, 1, 3] = 1  # no goal column below the goal
    grid = VoxelGrid(occ, cell_m=5.0)
    ms = move_set("pitch_limited", 30.0, 2)
    r = APF(max_iterations=2000).plan(Problem(grid, (1, 1, 0), (3, 1, 5), motion=ms, takeoff_top_z=5))
    assert r.ok
    assert_legal_moves(occ, r.path, pitch_moves(30.0, 2), (1, 1, 0), (3, 1, 5), 5)
    r = APF(max_iterations=2000).plan(Problem(grid, (1, 1, 0), (3, 1, 5), motion=ms, takeoff_top_z=0))
    # every state the walk can reach is a dead end: proven, not a timeout
    assert r.status is Status.UNREACHABLE and len(r.path) == 0 and "dead end" in r.message


@pytest.mark.parametrize("occ, s, g", corner_touching_pockets())
def test_pockets_touching_at_an_edge_or_corner_are_unreachable(occ, s, g):
    assert shortest_path(occ, s, g)[1] is None
    r = APF().plan(Problem(VoxelGrid(occ), s, g))
    assert r.status is Status.UNREACHABLE and r.iterations == 0 and len(r.path) == 0


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 999))
def test_unreachable_exactly_when_the_reference_finds_no_path(seed):
    """On dense random blocks (seeds 0..999 measured: 68 unreachable pairs, every
    reachable one solved within 91 steps): ``unreachable`` iff the reference finds no
    path, and every reachable goal is reached."""
    occ, s, g = random_blocks(seed)
    opt_cells, _ = shortest_path(occ, s, g)
    grid = VoxelGrid(occ, cell_m=5.0)
    r = APF(max_iterations=CITY_STEPS, time_budget_s=60.0).plan(Problem(grid, s, g))
    if not np.isfinite(opt_cells):
        assert r.status is Status.UNREACHABLE and r.iterations == 0
        return
    assert r.ok, f"reachable goal not reached: {r.status} {r.message}"
    assert path_is_legal(occ, r.path) and tuple(r.path[0]) == s and tuple(r.path[-1]) == g
    assert r.length_m >= grid.cell_m * opt_cells - 1e-9


@pytest.mark.parametrize(
    "kw, key",
    [
        (dict(time_budget_s=0.0), "planner.time_budget_s"),
        (dict(time_budget_s=float("nan")), "planner.time_budget_s"),
        (dict(max_iterations=0), "planner.max_iterations"),
        (dict(max_escapes=-1), "planner.max_escapes"),
        (dict(attract_gain=-1.0), "planner.attract_gain"),
        (dict(repulse_gain=float("nan")), "planner.repulse_gain"),
        (dict(influence_m=0.0), "planner.influence_m"),
    ],
)
def test_bad_config_names_key_and_value(kw, key):
    with pytest.raises(ConfigError) as e:
        APFConfig(**kw)
    assert str(e.value).startswith(f"{key}={kw[key.split('.')[1]]!r}")


def test_yaml_builds_the_planner():
    y = OmegaConf.load(CONF_DIR / "planner" / "apf.yaml")
    assert list(y.pop("defaults")) == ["apf_schema"]
    assert isinstance(make_planner(OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(APFConfig), y))), APF)


# -- yaw (eq. 14) by construction ----------------------------------------------------------


def yaw_dijkstra_ref(occ, start, goal, moves, max_yaw_deg, top):
    """Least length (cells) from ``start`` to ``goal`` over the move graph in which every turn
    keeps the yaw limit; inf when there is none. Written out: states are (voxel, heading),
    the heading being the primitive horizontal direction of the last non-vertical move
    (None at the start; a vertical move keeps it), a non-vertical move is allowed when the
    angle between its horizontal part and the heading is at most the limit; plain heapq
    Dijkstra over those states, moves checked with the move rule of naive_motion."""
    import heapq

    nz, ny, nx = occ.shape

    def heading(d):
        g = math.gcd(abs(d[0]), abs(d[1]))
        return (d[0] // g, d[1] // g)

    def turn_ok(h, d):
        if h is None or d[:2] == (0, 0):
            return True
        cos = (h[0] * d[0] + h[1] * d[1]) / (math.hypot(*h) * math.hypot(d[0], d[1]))
        return math.degrees(math.acos(max(-1.0, min(1.0, cos)))) <= max_yaw_deg + 1e-9

    moves = sorted(moves)
    best = {(tuple(start), None): 0.0}
    heap = [(0.0, 0, tuple(start), None)]
    tie = 0
    while heap:
        g, _, v, h = heapq.heappop(heap)
        if g > best[(v, h)]:
            continue
        if v == tuple(goal):
            return g
        for d in moves:
            w = (v[0] + d[0], v[1] + d[1], v[2] + d[2])
            if not (0 <= w[0] < nx and 0 <= w[1] < ny and 0 <= w[2] < nz) or not turn_ok(h, d):
                continue
            if d[:2] == (0, 0):
                in_start = v[:2] == tuple(start[:2]) and max(v[2], w[2]) <= top
                if not (in_start or v[:2] == tuple(goal[:2])):
                    continue
            if not legal(occ, v, d):
                continue
            hw = h if d[:2] == (0, 0) else heading(d)
            ng = g + math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
            if ng < best.get((w, hw), np.inf) - 1e-12:
                best[(w, hw)] = ng
                tie += 1
                heapq.heappush(heap, (ng, tie, w, hw))
    return np.inf


def assert_turns_within(grid, path, max_yaw_deg):
    """Every turn of the voxel path within the limit: by the written-out angle of
    naive_motion and by the mission's own checker on the flown points (eq. 14)."""
    assert max_turn_deg(path) <= max_yaw_deg + 1e-9
    assert not yaw_violations(grid.voxel_to_world(path), max_yaw_deg)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 1299), st.sampled_from([30.0, 45.0, 60.0, 90.0, 135.0]))
def test_pitch_limited_paths_keep_the_yaw_limit_and_reach_every_reachable_goal(seed, max_yaw):
    """Pitch (eq. 13) and yaw (eq. 14) by construction: every APF step is a legal move of the
    pitch-limited set and every turn is within ``uav.max_yaw_deg``; APF reaches the goal
    whenever the (voxel, heading) Dijkstra does and never claims more, and a goal it
    proves unreachable is one the reference cannot reach either."""
    occ = random_city(seed, nx=12, ny=12, nz=5, boxes=8, max_side=4)
    rng = np.random.default_rng(seed)
    start = random_free_voxel(occ, rng)
    start = (start[0], start[1], 0)
    top = int(rng.integers(1, occ.shape[0]))
    occ[: top + 1, start[1], start[0]] = 0  # the take-off shaft
    goal = random_free_voxel(occ, rng)
    moves = pitch_moves(30.0, 2)
    grid = VoxelGrid(occ, cell_m=5.0)
    uav = UAVSpec(max_yaw_deg=max_yaw)
    p = Problem(grid, start, goal, uav=uav, motion=move_set("pitch_limited", 30.0, 2), takeoff_top_z=top)
    r = APF(max_iterations=CITY_STEPS, time_budget_s=60.0).plan(p)
    ref = yaw_dijkstra_ref(occ, start, goal, moves, max_yaw, top)
    if not np.isfinite(ref):
        assert r.status in (Status.UNREACHABLE, Status.TIMEOUT) and len(r.path) == 0
        return
    assert r.status is not Status.UNREACHABLE, r.message  # never a false proof
    assert r.ok, f"reachable goal not reached: {r.status} {r.message}"
    assert tuple(r.path[0]) == start and tuple(r.path[-1]) == goal
    assert_legal_moves(occ, r.path, moves, start, goal, top)
    assert_turns_within(grid, r.path, max_yaw)
    assert r.length_m == pytest.approx(grid.cell_m * path_length_cells(r.path), rel=1e-12, abs=1e-12)
    assert r.length_m >= grid.cell_m * ref - 1e-9


def corridor_with_dead_end(width_cells=1):
    """One layer: a 1-wide corridor runs from the start straight toward the goal and ends
    in a wall; the way round leaves it at its mouth. A walk drawn into the corridor
    cannot turn round inside it under a 90 deg yaw limit: it must be proven a dead end."""
    occ = np.ones((1, 9, 24), np.uint8)
    occ[0, 4, 1:16] = 0  # the corridor, x = 1..15 at y = 4 (dead end at x = 15)
    occ[0, 1:8, 1] = 0  # the start's cross street at x = 1
    occ[0, 1, 1:23] = 0  # the way round along y = 1
    occ[0, 1:8, 22] = 0  # down to the goal's street at x = 22
    occ[0, 4, 17:23] = 0  # the goal's stub, beyond the wall at x = 16
    return VoxelGrid(occ, cell_m=5.0), (1, 4, 0), (18, 4, 0)


def test_dead_end_corridor_is_backed_out_of_and_the_path_keeps_the_limits():
    grid, s, g = corridor_with_dead_end()
    ms = move_set("pitch_limited", 30.0, 2)
    moves = pitch_moves(30.0, 2)
    assert np.isfinite(yaw_dijkstra_ref(grid.occ, s, g, moves, 90.0, 0))
    r = APF(max_iterations=CITY_STEPS).plan(Problem(grid, s, g, motion=ms, takeoff_top_z=0))
    assert r.ok, r.message
    assert "0 local-minimum escapes" not in r.message
    assert_legal_moves(grid.occ, r.path, moves, s, g, 0)
    assert_turns_within(grid, r.path, 90.0)
    assert all(v[1] != 4 or v[0] in (1, 2) or v[0] >= 17 for v in r.path[1:-1].tolist())  # the dead end is cut


def test_goal_behind_a_sharp_corner_is_unreachable_within_a_tight_yaw_limit():
    """An L of 1-wide corridors: the 90 deg corner can be flown at 90 deg but not at 30;
    at 30 deg APF proves it (status unreachable) as the (voxel, heading) reference does."""
    occ = np.ones((1, 8, 8), np.uint8)
    occ[0, 1, 1:7] = 0
    occ[0, 1:7, 6] = 0
    grid = VoxelGrid(occ, cell_m=5.0)
    s, g = (1, 1, 0), (6, 6, 0)
    ms = move_set("pitch_limited", 30.0, 2)
    moves = pitch_moves(30.0, 2)
    for lim, ok in ((90.0, True), (30.0, False)):
        assert np.isfinite(yaw_dijkstra_ref(occ, s, g, moves, lim, 0)) == ok
        r = APF(max_iterations=CITY_STEPS).plan(Problem(grid, s, g, uav=UAVSpec(max_yaw_deg=lim), motion=ms,
                                                        takeoff_top_z=0))
        if ok:
            assert r.ok and max_turn_deg(r.path) <= lim + 1e-9
        else:
            assert r.status is Status.UNREACHABLE and "yaw limit" in r.message


def test_without_a_motion_model_no_yaw_limit_applies():
    """The 26 unit moves (MovingAI maps) keep the voxel as the state: as before, as RRT*."""
    grid, s, g = u_trap(depth=10)
    r = APF().plan(Problem(grid, s, g, uav=UAVSpec(max_yaw_deg=10.0)))
    assert r.ok and len({tuple(v) for v in r.path}) == len(r.path)


def test_a_trap_without_dead_ends_is_proven_and_left():
    """Random city 32 (12 x 12 x 5): the walk comes back to the take-off column with a heading
    whose every way on is dead, and the two column states, vertical moves keeping the
    heading, only reach each other. Neither is a dead end, so basin filling alone bounced
    between them until the budget ran out (20,000 steps); the trap check proves them dead."""
    occ = random_city(32, nx=12, ny=12, nz=5, boxes=8, max_side=4)
    rng = np.random.default_rng(32)
    start = random_free_voxel(occ, rng)
    start = (start[0], start[1], 0)
    top = int(rng.integers(1, occ.shape[0]))
    occ[: top + 1, start[1], start[0]] = 0
    goal = random_free_voxel(occ, rng)
    assert (start, goal, top) == ((7, 6, 0), (9, 5, 4), 1)
    grid = VoxelGrid(occ, cell_m=5.0)
    moves = pitch_moves(30.0, 2)
    assert np.isfinite(yaw_dijkstra_ref(occ, start, goal, moves, 90.0, top))
    r = APF(max_iterations=CITY_STEPS).plan(Problem(grid, start, goal, motion=move_set("pitch_limited", 30.0, 2),
                                                     takeoff_top_z=top))
    assert r.ok, r.message
    assert r.iterations < 2_000
    assert_legal_moves(occ, r.path, moves, start, goal, top)
    assert_turns_within(grid, r.path, 90.0)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.2, 0.7))
def test_sparse_components_match_3d_labelling(seed, density):
    """The layer-by-layer components against scipy's 3D face-connected labelling: the same
    partition of the free voxels, and only voxels outside the largest component stored."""
    from scipy import ndimage

    from uavfire.planners.apf import SparseComponents

    rng = np.random.default_rng(seed)
    occ = (rng.random((5, 6, 7)) < density).astype(np.uint8)
    lab, n = ndimage.label(occ == 0)  # 3D default structure: face neighbours
    sc = SparseComponents(VoxelGrid(occ))
    free = np.argwhere(occ == 0)[:, ::-1]
    mine = np.array([sc.component(v) for v in free])
    theirs = lab[free[:, 2], free[:, 1], free[:, 0]]
    # a bijection between the labellings
    pairs = set(zip(mine.tolist(), theirs.tolist()))
    assert len(pairs) == len(set(mine.tolist())) == len(set(theirs.tolist())) == n
    if n:
        biggest = np.bincount(theirs).argmax()
        assert len(sc.idx) == int((theirs != biggest).sum())


def cut_loops_ref(keys):
    """Walk positions kept after cutting loops, written out: keep a list; on a key already
    in it, drop everything after its first occurrence."""
    out = []
    for i, k in enumerate(keys):
        firsts = [j for j, p in enumerate(out) if keys[p] == k]
        if firsts:
            del out[firsts[0] + 1:]
        else:
            out.append(i)
    return out


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 12), max_size=80))
def test_state_loop_cut_matches_the_written_out_rule(keys):
    from uavfire.planners.apf import _cut_state_loops

    keys = np.array(keys, np.int64)
    assert _cut_state_loops(keys).tolist() == cut_loops_ref(keys.tolist())
