"""The motion model (uavfire.motion) and the search over it (uavfire.planners.lattice)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from naive_motion import dijkstra_cost, legal, legal_mask, pitch_moves, swept_voxels
from reference import GRID26, box_free, free_mask, move_time_s, rule_offsets, shortest_path, sweep_free
from uavfire.errors import ConfigError
from uavfire.grid import VoxelGrid
from uavfire.motion import MAX_REACH, move_set, supercover
from uavfire.planners.common import KernelCode
from uavfire.planners.lattice import LatticeTables, lattice_buffers, lattice_search
from uavfire.uav import UAVSpec


def test_pitch_limited_set_at_30_deg_has_the_paper_climbs_and_nothing_steeper():
    ms = move_set("pitch_limited", 30.0, 2)
    moves = {tuple(int(c) for c in d) for d in ms.moves}
    for d in [(2, 0, 1), (2, 1, 1), (2, 2, 1), (-2, 1, -1), (1, 0, 0), (1, 1, 0), (2, 1, 0)]:
        assert d in moves
    for d in [(1, 0, 1), (1, 1, 1), (2, 0, 2), (2, 0, 0), (2, 2, 0)]:
        assert d not in moves
    assert moves == pitch_moves(30.0, 2)
    angles = sorted({round(math.degrees(math.atan2(abs(d[2]), math.hypot(d[0], d[1]))), 1)
                     for d in moves if d[2] and (d[0] or d[1])})
    assert angles == [19.5, 24.1, 26.6]
    assert ms.steepest_deg == pytest.approx(math.degrees(math.atan(0.5)))
    assert int(ms.vertical.sum()) == 2  # (0, 0, +-1): legal only in exempt columns


def test_pitch_limited_set_at_45_deg_contains_the_unit_climbs():
    moves = {tuple(int(c) for c in d) for d in move_set("pitch_limited", 45.0, 1).moves}
    assert {(1, 0, 1), (1, 1, 1), (0, -1, -1)} <= moves
    assert moves == pitch_moves(45.0, 1)


@pytest.mark.parametrize("pitch,reach", [(30.0, 1), (30.0, 3), (20.0, 3), (60.0, 2), (10.0, 2)])
def test_move_sets_match_the_reference(pitch, reach):
    ms = move_set("pitch_limited", pitch, reach)
    assert {tuple(int(c) for c in d) for d in ms.moves} == pitch_moves(pitch, reach)
    np.testing.assert_allclose(ms.cells, np.sqrt((ms.moves**2).sum(axis=1)))


def test_supercover_matches_the_sampled_reference_for_every_move():
    for reach in (1, 2, 3):
        for d in move_set("pitch_limited", 50.0 if reach == 3 else 80.0, reach).moves:
            assert {tuple(int(c) for c in e) for e in supercover(d)} == swept_voxels(d), d


def test_grid26_sweep_is_the_no_corner_cutting_box():
    ms = move_set("grid26")
    assert ms.n == 26 and not ms.vertical.any()
    for d, sw in zip(ms.moves, ms.sweep):
        box = {(ex, ey, ez) for ex in {0, d[0]} for ey in {0, d[1]} for ez in {0, d[2]}} - {(0, 0, 0)}
        assert {tuple(int(c) for c in e) for e in sw} == box


@pytest.mark.parametrize("key,kw", [
    ("uav.max_pitch_deg", dict(max_pitch_deg=0.0)),
    ("uav.max_pitch_deg", dict(max_pitch_deg=90.0)),
    ("uav.max_pitch_deg", dict(max_pitch_deg=float("nan"))),
    ("motion.reach", dict(reach=0)),
    ("motion.reach", dict(reach=MAX_REACH + 1)),
    ("motion.model", dict(model="hexagonal")),
    ("motion.vertical", dict(vertical="sometimes")),
])
def test_bad_motion_parameters_are_refused_by_name(key, kw):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        move_set(**{"model": "pitch_limited", "max_pitch_deg": 30.0, "reach": 2, "vertical": "columns", **kw})


def _search(occ, start, goal, ms, **kw):
    grid = VoxelGrid(occ)
    tables = LatticeTables(grid, ms)
    return lattice_search(tables, lattice_buffers(tables), start, goal, UAVSpec(), **kw)


def _random_case(rng, shape=(5, 9, 9), density=0.25):
    occ = (rng.random(shape) < density).astype(np.uint8)
    free = np.argwhere(occ == 0)
    a, b = free[rng.choice(len(free), 2, replace=False)]
    return occ, (int(a[2]), int(a[1]), int(a[0])), (int(b[2]), int(b[1]), int(b[0]))


@pytest.mark.parametrize("seed", range(3))
def test_masks_are_the_move_rules_at_every_voxel(seed):
    """The references' vectorised legality (one array per move: ``legal_mask``,
    ``reference.free_mask``) is the written-out rule itself, voxel by voxel: the sweep rule
    for long and unit moves, the box rule for the 26 unit moves, at the border too."""
    rng = np.random.default_rng(seed)
    occ = (rng.random((5, 6, 7)) < 0.25).astype(np.uint8)
    moves = pitch_moves(30.0, 3) | pitch_moves(45.0, 1) | {(0, 0, 1), (0, 0, -1)}
    for d in sorted(moves):
        mask = legal_mask(occ, d)
        for z, y, x in np.ndindex(occ.shape):
            assert mask[z, y, x] == legal(occ, (x, y, z), d), (d, (x, y, z))
    for m in GRID26:
        mask = free_mask(occ, rule_offsets(box_free, m))
        for z, y, x in np.ndindex(occ.shape):
            assert mask[z, y, x] == box_free(occ, (x, y, z), m), (m, (x, y, z))


@pytest.mark.parametrize("seed", range(3))
def test_reference_dijkstra_reads_the_masks_as_it_called_the_rule(seed):
    """``reference.shortest_path`` with the masks of the written-out rules pops and returns
    what it did calling the rule at every step (the same cost and the same path)."""
    rng = np.random.default_rng(seed)
    occ = (rng.random((6, 12, 12)) < 0.3).astype(np.uint8)
    free = np.argwhere(occ == 0)
    a, b = free[0][::-1], free[-1][::-1]
    for moves, rule in [(GRID26, box_free), (sorted(pitch_moves(30.0, 2) | {(0, 0, 1), (0, 0, -1)}), sweep_free)]:
        calling = lambda o, v, m, rule=rule: rule(o, v, m)  # noqa: E731 - not the rule itself: no masks
        assert shortest_path(occ, a, b, moves, rule) == shortest_path(occ, a, b, moves, calling)


@pytest.mark.parametrize("seed", range(40))
def test_exact_search_equals_dijkstra_over_the_same_move_graph(seed):
    rng = np.random.default_rng(seed)
    reach = 1 + seed % 2 + (seed % 7 == 0)
    pitch = [30.0, 45.0, 20.0][seed % 3]
    vertical = "anywhere" if seed % 5 == 0 else "columns"
    occ, s, t = _random_case(rng)
    ms = move_set("pitch_limited", pitch, reach, vertical)
    top = None if seed % 4 else int(rng.integers(0, occ.shape[0]))
    code, _exp, _d, cost_m, path = _search(occ, s, t, ms, takeoff_top_z=top)
    ref = dijkstra_cost(occ, s, t, {tuple(int(c) for c in d) for d in ms.moves}, vertical, top)
    if math.isinf(ref):
        assert code == KernelCode.UNREACHABLE
        return
    assert code == KernelCode.OK
    assert cost_m == pytest.approx(ref * 5.0, abs=1e-9)
    # the path is made of legal moves of the set, and its length is the cost
    steps = np.diff(path, axis=0)
    moves = {tuple(int(c) for c in d) for d in ms.moves}
    for v, d in zip(path[:-1], steps):
        d = tuple(int(c) for c in d)
        assert d in moves and legal(occ, v, d)
    assert np.sqrt((steps**2).sum(axis=1)).sum() * 5.0 == pytest.approx(cost_m)


def test_vertical_moves_only_in_the_start_and_goal_columns():
    # a 3-wide, 1-deep slot: a 26.6 deg climb needs 2 cells of run per layer, so the
    # 5 layers up to the goal need the exempt vertical columns
    occ = np.ones((6, 3, 5), np.uint8)
    occ[:, 1, 1:4] = 0
    ms = move_set("pitch_limited", 30.0, 2)
    code, _e, _d, cost, path = _search(occ, (1, 1, 0), (3, 1, 5), ms, takeoff_top_z=5)
    assert code == KernelCode.OK
    assert cost == pytest.approx(5.0 * (4 + math.sqrt(5)))  # 4 layers up the start column, one (2,0,1) climb
    code, *_ = _search(occ, (1, 1, 0), (3, 1, 5), ms, takeoff_top_z=0)
    assert code == KernelCode.OK  # the goal column still allows the final vertical climb
    occ[0:5, 1, 3] = 1  # no goal column below the goal
    code, *_ = _search(occ, (1, 1, 0), (3, 1, 5), ms, takeoff_top_z=5)
    assert code == KernelCode.OK  # up the take-off column to layer 4, then one (2,0,1) climb
    code, *_ = _search(occ, (1, 1, 0), (3, 1, 5), ms, takeoff_top_z=0)
    assert code == KernelCode.UNREACHABLE  # no exempt column reaches: eq. 13 forbids every climb here
    code, *_ = _search(occ, (1, 1, 0), (3, 1, 5), move_set("pitch_limited", 30.0, 2, "anywhere"), takeoff_top_z=0)
    assert code == KernelCode.OK  # hover-climb anywhere


@pytest.mark.parametrize("seed", range(12))
def test_eq16_weights_match_dijkstra_with_the_same_step_costs(seed):
    rng = np.random.default_rng(100 + seed)
    occ, s, t = _random_case(rng)
    ms = move_set("pitch_limited", 30.0, 2)
    uav = UAVSpec()
    a, b = float(rng.uniform(0.1, 2.0)), float(rng.uniform(0.0, 20.0))

    def step(d):
        length = math.sqrt(sum(c * c for c in d))
        # per cell edge: eq. 16 with the reference's eq. 8-9 move time (the speed envelope)
        return a * length + b * move_time_s(d, 1.0, uav.cruise_mps, uav.ascent_mps, uav.descent_mps)

    code, _e, _d, cost, _p = _search(occ, s, t, ms, a0=a, b0=b)
    ref = dijkstra_cost(occ, s, t, {tuple(int(c) for c in d) for d in ms.moves}, cost=step)
    if math.isinf(ref):
        assert code == KernelCode.UNREACHABLE
    else:
        assert code == KernelCode.OK and cost == pytest.approx(ref * 5.0, rel=1e-12)


@pytest.mark.parametrize("a,b", [(1.0, 0.0), (1.0, 3.0), (0.0, 1.0), (0.3, 30.0)])
def test_gauge_heuristic_is_consistent_and_exact_on_lattice_offsets(a, b):
    from uavfire.planners.lattice import gauge, gauge_h

    ms = move_set("pitch_limited", 30.0, 2)
    uav = UAVSpec()
    costs = a * ms.cells + b * uav.move_times_s(ms.moves)
    fold = b == 0.0
    W = gauge(ms, costs, fold)
    rng = np.random.default_rng(7)
    for _ in range(300):
        d = rng.integers(-12, 13, 3)
        h = gauge_h(int(d[0]), int(d[1]), int(d[2]), W, fold)
        for m, mv in enumerate(ms.moves):
            e = d - mv
            assert h <= costs[m] + gauge_h(int(e[0]), int(e[1]), int(e[2]), W, fold) + 1e-9
    # on an empty grid with vertical moves everywhere the bound is the LP relaxation:
    # never above the Dijkstra cost, and equal to it on offsets the moves tile exactly
    occ = np.zeros((5, 9, 9), np.uint8)
    moves = {tuple(int(c) for c in mv): float(c) for mv, c in zip(ms.moves, costs)}
    for t in [(8, 4, 2), (8, 8, 4), (6, 0, 3), (8, 2, 0), (3, 1, 4)]:
        ref = dijkstra_cost(occ, (0, 0, 0), t, set(moves), "anywhere", cost=lambda d: moves[d])
        h = gauge_h(t[0], t[1], t[2], W, fold)
        assert h <= ref + 1e-9
        if t in [(8, 4, 2), (8, 8, 4), (6, 0, 3)] and b == 0:
            assert h == pytest.approx(ref)


@pytest.mark.parametrize("seed", range(6))
def test_fleet_coupled_time_term_limits(seed):
    """eq. 16 against the fleet's last arrival: far in the future, time costs nothing
    (the distance-only optimum); in the past, it is the plain time term."""
    rng = np.random.default_rng(200 + seed)
    occ, s, t = _random_case(rng)
    ms = move_set("pitch_limited", 30.0, 2)
    plain = _search(occ, s, t, ms, a0=1.0, b0=10.0)
    if plain[0] != KernelCode.OK:
        return
    past = _search(occ, s, t, ms, a0=1.0, b0=10.0, last_arrival_s=-1e9)
    assert past[0] == KernelCode.OK and past[3] == pytest.approx(plain[3])
    far = _search(occ, s, t, ms, a0=1.0, b0=10.0, last_arrival_s=1e9)
    length_only = _search(occ, s, t, ms, a0=1.0, b0=0.0)
    assert far[0] == KernelCode.OK and far[3] == pytest.approx(length_only[3])
    # in between: never cheaper than the distance part alone, never dearer than uncoupled
    mid = _search(occ, s, t, ms, a0=1.0, b0=10.0, last_arrival_s=5.0)
    assert length_only[3] - 1e-9 <= mid[3] <= plain[3] + 1e-9


def _check_against_dijkstra(occ, s, t, ms, result, top=None):
    code, _exp, _d, cost_m, path = result
    ref = dijkstra_cost(occ, s, t, {tuple(int(c) for c in d) for d in ms.moves}, "columns", top)
    if math.isinf(ref):
        assert code == KernelCode.UNREACHABLE
        return
    assert code == KernelCode.OK
    assert cost_m == pytest.approx(ref * 5.0, abs=1e-9)
    assert tuple(path[0]) == s and tuple(path[-1]) == t
    for v, d in zip(path[:-1], np.diff(path, axis=0)):
        assert legal(occ, v, tuple(int(c) for c in d))


def test_exact_search_resumes_when_its_heap_fills_and_its_words_wrap(monkeypatch):
    # exact A* (a = 1, b = 0) runs the decrease-key kernel: a heap that starts with one
    # entry must grow (the kernel stops, the caller doubles it and resumes) without
    # changing the result; queries on one set of buffers are told apart by generations,
    # and when the word tags would wrap the words are cleared, not misread
    import uavfire.planners.lattice as lattice

    monkeypatch.setattr(lattice, "EXACT_HEAP_START", 1)
    rng = np.random.default_rng(11)
    occ, _s, _t = _random_case(rng, shape=(6, 16, 16), density=0.2)
    ms = move_set("pitch_limited", 30.0, 2)
    tables = LatticeTables(VoxelGrid(occ), ms)
    buf = lattice_buffers(tables)
    free = np.argwhere(occ == 0)
    for k in range(6):
        a, b = free[rng.choice(len(free), 2, replace=False)]
        s, t = (int(a[2]), int(a[1]), int(a[0])), (int(b[2]), int(b[1]), int(b[0]))
        if k == 3:
            buf.word_gen = lattice.WORD_GENS - 1  # the next query clears the words first
        _check_against_dijkstra(occ, s, t, ms, lattice_search(tables, buf, s, t, UAVSpec()))
        if k == 3:
            assert buf.word_gen == 1
    assert buf.heap[1].size // 2 > 1  # it did grow


def test_general_search_resumes_when_its_heap_fills_and_its_words_wrap(monkeypatch):
    # the general kernel (weights, reduced neighbourhood, eq. 16 as written) on the same
    # indexed heap: a heap that starts with one entry grows (stop, double, resume) and a
    # wrap of its own word generations clears them; neither may change any result, and a
    # search on buffers an exact search used before (and the other way round) is unchanged
    import uavfire.planners.lattice as lattice

    rng = np.random.default_rng(5)
    occ, _s, _t = _random_case(rng, shape=(6, 16, 16), density=0.2)
    ms = move_set("pitch_limited", 30.0, 2)
    free = np.argwhere(occ == 0)
    pairs = [free[rng.choice(len(free), 2, replace=False)] for _ in range(6)]
    queries = [((int(a[2]), int(a[1]), int(a[0])), (int(b[2]), int(b[1]), int(b[0]))) for a, b in pairs]
    kws = [dict(a0=1.0, b0=0.0, a1=0.5, b1=11.5, reduced=True, cone_deg=135.0, penalty_cells=4.0, h_now=True),
           dict(h_weight=1.5), dict(a0=1.0, b0=0.5, reduced=True, cone_deg=90.0, penalty_cells=0.0)]

    def run(tables, buf, s, t, kw):
        code, exp, d, cost, path = lattice_search(tables, buf, s, t, UAVSpec(), **kw)
        return code, exp, d, cost, None if path is None else path.tolist()

    fresh = []
    for s, t in queries:
        for kw in kws:
            tb = LatticeTables(VoxelGrid(occ), ms)
            fresh.append(run(tb, lattice_buffers(tb), s, t, kw))
    monkeypatch.setattr(lattice, "EXACT_HEAP_START", 1)
    tables = LatticeTables(VoxelGrid(occ), ms)
    buf = lattice_buffers(tables)
    got = []
    for k, (s, t) in enumerate(queries):
        if k == 3:
            buf.gword_gen = lattice.GWORD_GENS - 1  # the next query clears the words first
        for kw in kws:
            got.append(run(tables, buf, s, t, kw))
        if k == 3:
            assert buf.gword_gen == len(kws)
        _check_against_dijkstra(occ, s, t, ms, lattice_search(tables, buf, s, t, UAVSpec()))  # exact, same buffers
    assert got == fresh
    assert any(r[0] == KernelCode.OK for r in got)
    assert buf.heap[1].size // 2 > 1  # it did grow


@pytest.mark.parametrize("seed", range(3))
def test_exact_search_on_larger_grids_equals_dijkstra(seed):
    # open sets of hundreds of voxels: a heap several levels deep (8 children a node)
    rng = np.random.default_rng(300 + seed)
    occ, s, t = _random_case(rng, shape=(6, 28, 28), density=0.15)
    ms = move_set("pitch_limited", 30.0, 2)
    _check_against_dijkstra(occ, s, t, ms, _search(occ, s, t, ms))


def test_exact_search_stops_at_its_expansion_budget():
    occ = np.zeros((3, 5, 30), np.uint8)
    ms = move_set("pitch_limited", 30.0, 2)
    code, exp, _d, cost, path = _search(occ, (0, 2, 1), (29, 2, 1), ms, max_expansions=4)
    assert code == KernelCode.BUDGET and exp == 4 and math.isinf(cost) and path is None
    code, *_ = _search(occ, (0, 2, 1), (29, 2, 1), ms, max_expansions=10_000)
    assert code == KernelCode.OK


@pytest.mark.parametrize("seed", range(4))
def test_clear_voxels_are_those_whose_blocks_are_all_free(seed):
    # voxel_clear lets an expansion skip its block read: a node may be marked clear only
    # when its block (+-reach in x, y, +-reach_z in z) lies in the padded grid and holds no
    # blocked or border voxel; checked voxel by voxel on the padded grid (x spans several
    # 64-bit words, so the word-crossing shifts are exercised)
    rng = np.random.default_rng(40 + seed)
    occ = (rng.random((9, 37, 150)) < [0.0, 0.0005, 0.002, 0.01][seed]).astype(np.uint8)
    ms = move_set("pitch_limited", 30.0, 1 + seed % 2)
    tb = LatticeTables(VoxelGrid(occ), ms)
    pad, r, rz = tb.pad, ms.reach, ms.reach_z
    po = np.pad(occ, pad, constant_values=1)
    vc = tb.vclear
    assert vc.size * 64 == tb.n_nodes
    n_clear = 0
    for z in range(tb.pz):
        for y in range(tb.py):
            for x in range(tb.px):
                u = tb.node((x - pad, y - pad, z - pad))
                inside = x >= r and y >= r and z >= rz and x + r < tb.px and y + r < tb.py and z + rz < tb.pz
                free = inside and not po[z - rz:z + rz + 1, y - r:y + r + 1, x - r:x + r + 1].any()
                assert bool((int(vc[u >> 6]) >> (u & 63)) & 1) == free, (x, y, z)
                n_clear += free
    assert n_clear > 0  # not vacuous
    assert int(sum(bin(int(w)).count("1") for w in vc)) == n_clear  # nothing set outside the padded grid


def test_a_clear_node_in_an_exempt_column_tests_no_earlier_block():
    # An expansion at a clear node skips its block read, so the block scratch still holds an
    # earlier expansion's block (this query's or a previous one's); in the take-off and goal
    # columns the legal moves are picked out one by one, and they must not be tested against
    # that stale block. Here the start is clear and in its own column, and the scratch is
    # all set, as after a block full of buildings: the search must still find Dijkstra's cost.
    occ = np.zeros((8, 16, 16), np.uint8)
    ms = move_set("pitch_limited", 30.0, 2)
    tables = LatticeTables(VoxelGrid(occ), ms)
    buf = lattice_buffers(tables)
    s, t = (8, 8, 3), (13, 8, 4)
    assert (int(tables.vclear[tables.node(s) >> 6]) >> (tables.node(s) & 63)) & 1  # the start is clear
    _check_against_dijkstra(occ, s, t, ms, lattice_search(tables, buf, s, t, UAVSpec()))
    blocked = buf.scratch[0]
    blocked[:] = np.uint64(2**64 - 1)
    _check_against_dijkstra(occ, s, t, ms, lattice_search(tables, buf, s, t, UAVSpec()))


def test_exact_search_through_clear_voxels_equals_dijkstra():
    # a sparse grid: most expansions lie at clear voxels and skip their block read
    rng = np.random.default_rng(77)
    occ, s, t = _random_case(rng, shape=(10, 36, 36), density=0.0015)
    ms = move_set("pitch_limited", 30.0, 2)
    tables = LatticeTables(VoxelGrid(occ), ms)
    assert tables.vclear.any()
    _check_against_dijkstra(occ, s, t, ms, _search(occ, s, t, ms))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_brick_deltas_are_node_differences(seed):
    """Each move's node offset from every local position of a brick lands on the node of the
    moved voxel (the slow, obvious way: both nodes from coordinates), across brick borders
    in every direction."""
    from uavfire.planners.lattice import BRICK_VOXELS, brick_deltas

    rng = np.random.default_rng(seed)
    moves = rng.integers(-9, 10, size=(int(rng.integers(1, 60)), 3))
    nbx, nby = int(rng.integers(3, 40)), int(rng.integers(3, 40))

    def node(x, y, z):
        b = ((z // 4) * nby + y // 8) * nbx + x // 8
        return b * 256 + (z % 4) * 64 + (y % 8) * 8 + x % 8

    d = brick_deltas(moves, nbx, nby)
    assert d.shape == (BRICK_VOXELS, len(moves)) and d.dtype == np.uint64
    bx, by, bz = 2 * 8, 2 * 8, 3 * 4  # a brick away from the low border: every move stays inside
    for loc in range(BRICK_VOXELS):
        x, y, z = bx + loc % 8, by + (loc // 8) % 8, bz + loc // 64
        u = node(x, y, z)
        for m, (mx, my, mz) in enumerate(moves):
            v = node(x + int(mx), y + int(my), z + int(mz))
            assert (u + int(d[loc, m])) % 2**64 == v


@pytest.mark.parametrize("pitch, reach", [(30.0, 2), (30.0, 3), (45.0, 1), (20.0, 3)])
def test_vector_gauge_equals_the_scalar_gauge_to_the_bit(pitch, reach):
    # the exact kernel's heuristic, 8 vertices at a time, must give the very same float as
    # gauge_h (the f keys, hence the expansion order, depend on it to the last bit)
    from uavfire._numba import njit
    from uavfire.planners.lattice import cached_gauge, gauge_h, gauge_h8, gauge_lanes

    @njit
    def both(W, wl, d):
        out = np.empty((d.shape[0], 2))
        for i in range(d.shape[0]):
            out[i, 0] = gauge_h(d[i, 0], d[i, 1], d[i, 2], W, True)
            out[i, 1] = gauge_h8(d[i, 0], d[i, 1], d[i, 2], wl[0], wl[1], wl[2])
        return out

    ms = move_set("pitch_limited", pitch, reach)
    W = cached_gauge(ms, ms.cells, True)
    d = np.random.default_rng(reach).integers(-3000, 3000, (20000, 3))
    out = both(W, gauge_lanes(W), d)
    assert np.array_equal(out[:, 0], out[:, 1])


@pytest.mark.parametrize("fold", [True, False])
def test_general_kernel_heuristic_equals_the_scalar_one_to_the_bit(fold):
    # lattice_kernel's gauges 8 vertices at a time (gauge_h8z, folded in z or not) and eq. 16's
    # bound built on them (_h_now8) must give the very floats of gauge_h and _h_now: the keys,
    # hence the expansion order and the rows, depend on them to the last bit
    from uavfire._numba import njit
    from uavfire.planners.lattice import _h_now, _h_now8, cached_gauge, gauge_h, gauge_h8z, gauge_lanes

    @njit
    def both(Wl, Wt, W0, W1, ll, tl, l0, l1, d, p, coupled):
        out = np.empty((d.shape[0], 4))
        for i in range(d.shape[0]):
            out[i, 0] = gauge_h(d[i, 0], d[i, 1], d[i, 2], W0, fold)
            out[i, 1] = gauge_h8z(d[i, 0], d[i, 1], d[i, 2], l0[0], l0[1], l0[2], fold)
            a, b = 1.0 - 0.5 * p[i], 11.5 * p[i]
            out[i, 2] = _h_now(d[i, 0], d[i, 1], d[i, 2], Wl, Wt, W0, W1, fold, p[i], a, b, 1.15, coupled, 7.0 * p[i], 3.0)
            out[i, 3] = _h_now8(d[i, 0], d[i, 1], d[i, 2], ll[0], ll[1], ll[2], tl[0], tl[1], tl[2], l0[0], l0[1], l0[2],
                                l1[0], l1[1], l1[2], fold, p[i], a, b, 1.15, coupled, 7.0 * p[i], 3.0)
        return out

    ms = move_set("pitch_limited", 30.0, 2)
    time_c = ms.cells / np.where(ms.moves[:, 2] > 0, 6.0, np.where(ms.moves[:, 2] < 0, 5.0, 23.0))
    Wl, Wt = cached_gauge(ms, ms.cells, True), cached_gauge(ms, time_c, False)
    W0, W1 = cached_gauge(ms, ms.cells, fold), cached_gauge(ms, 0.5 * ms.cells + 11.5 * time_c, fold)
    rng = np.random.default_rng(int(fold))
    d = rng.integers(-3000, 3000, (20000, 3))
    p = rng.random(20000) * (rng.random(20000) < 0.9)  # some at progress 0
    for coupled in (True, False):
        out = both(Wl, Wt, W0, W1, *(gauge_lanes(W) for W in (Wl, Wt, W0, W1)), d, p, coupled)
        assert np.array_equal(out[:, 0], out[:, 1])
        assert np.array_equal(out[:, 2], out[:, 3])


@pytest.mark.parametrize("seed", range(6))
def test_box_bits_are_the_padded_box_voxel_by_voxel(seed):
    """:func:`box_bits` against the obvious reference: bit ``x & 63`` of word
    ``(z py + y) rw + (x >> 6)`` set exactly where the padded box (border blocked) is not free,
    and the spare bits of every row set (x spans one and several words)."""
    from uavfire.planners.lattice import box_bits

    rng = np.random.default_rng(300 + seed)
    occ = (rng.random((7, 12, 90)) < 0.2).astype(np.uint8) * rng.integers(1, 3, (7, 12, 90)).astype(np.uint8)
    lo = [int(rng.integers(0, 20)), int(rng.integers(0, 6)), int(rng.integers(0, 3))]
    hi = [int(rng.integers(lo[0], 90)), int(rng.integers(lo[1], 12)), int(rng.integers(lo[2], 7))]
    pad = 1 + seed % 3
    nx, ny, nz = (hi[k] - lo[k] + 1 for k in range(3))
    px, py, pz = nx + 2 * pad, ny + 2 * pad, nz + 2 * pad
    rw = (px + 63) // 64 + 1
    bits = box_bits(occ, lo[0], lo[1], lo[2], nx, ny, nz, pad, rw)
    padded = np.ones((pz, py, rw * 64), bool)
    padded[pad:pad + nz, pad:pad + ny, pad:pad + nx] = occ[lo[2]:hi[2] + 1, lo[1]:hi[1] + 1, lo[0]:hi[0] + 1] != 0
    assert bits.shape == (pz * py * rw,)
    for z in range(pz):
        for y in range(py):
            for x in range(rw * 64):
                w = int(bits[(z * py + y) * rw + (x >> 6)])
                assert bool((w >> (x & 63)) & 1) == padded[z, y, x], (x, y, z)


def test_node_is_the_kernels_brick_node():
    from uavfire.planners.lattice import brick_node

    rng = np.random.default_rng(3)
    tables = LatticeTables(VoxelGrid(np.zeros((11, 29, 41), np.uint8)), move_set("pitch_limited", 30.0, 2))
    for v in rng.integers(0, [41, 29, 11], size=(200, 3)):
        x, y, z = (int(c) + tables.pad for c in v)
        assert tables.node(v) == int(brick_node(x, y, z, tables.nbx, tables.nby))


@pytest.mark.parametrize("seed", range(8))
def test_box_tables_on_a_pooled_buffer_search_as_a_box_grid(seed):
    """A search on :meth:`LatticeTables.box` (bitset packed from the grid, empty clear table)
    with one pooled buffer for all boxes (:func:`lattice_buffers` with ``n_nodes``) finds
    what a search on a copied box grid with its own tables and fresh buffers finds: the
    same code, expansions, cost and path."""
    rng = np.random.default_rng(500 + seed)
    occ = (rng.random((10, 30, 30)) < [0.0, 0.01, 0.1, 0.25][seed % 4]).astype(np.uint8)
    grid = VoxelGrid(occ, 5.0)
    ms = move_set("pitch_limited", [30.0, 45.0][seed % 2], 2)
    pool = lattice_buffers(LatticeTables.box(grid, ms, (0, 0, 0), (1, 1, 1)), 1 << 15)
    free = np.argwhere(occ == 0)[:, ::-1]
    n_ok = 0
    for _ in range(12):
        a, b = free[rng.choice(len(free), 2, replace=False)]
        m = int(rng.integers(0, 4))
        lo = np.maximum(np.minimum(a, b) - m, 0)
        hi = np.minimum(np.maximum(a, b) + m, [29, 29, 9])
        box = VoxelGrid(occ[lo[2]:hi[2] + 1, lo[1]:hi[1] + 1, lo[0]:hi[0] + 1], 5.0)
        want_tb = LatticeTables(box, ms)
        s, t = tuple(int(c) for c in a - lo), tuple(int(c) for c in b - lo)
        want = lattice_search(want_tb, lattice_buffers(want_tb), s, t, UAVSpec(), max_yaw_deg=90.0)
        got_tb = LatticeTables.box(grid, ms, lo, hi)
        assert got_tb.n_nodes == want_tb.n_nodes and not got_tb.vclear.any()
        assert np.array_equal(got_tb.bits, want_tb.bits) and got_tb.rw == want_tb.rw
        got = lattice_search(got_tb, pool, s, t, UAVSpec(), max_yaw_deg=90.0)
        assert got[:4] == want[:4]
        assert (got[4] is None) == (want[4] is None) and (got[4] is None or np.array_equal(got[4], want[4]))
        n_ok += got[0] == KernelCode.OK
    assert n_ok > 0


def test_lattice_search_refuses_a_voxel_off_the_grid():
    occ = np.zeros((6, 10, 12), np.uint8)
    tables = LatticeTables(VoxelGrid(occ), move_set("pitch_limited", 30.0, 2))
    for s, t in (((12, 0, 0), (1, 1, 1)), ((1, 1, 1), (0, -1, 0)), ((1, 1, 1), (0, 0, 6))):
        with pytest.raises(ValueError, match="outside the grid"):
            lattice_search(tables, lattice_buffers(tables), s, t, UAVSpec())


def test_released_buffers_read_zero_and_search_as_fresh_ones(monkeypatch):
    """:meth:`LatticeBuffers.release` gives the per-voxel pages back (they read as zeros) and
    drops a grown heap; every later query, exact or eq. 16 with the coupled time term, finds
    what it finds on fresh buffers. A planner's searcher releases after a large query when
    the process is resident beyond the bound (both lowered to 0 here)."""
    import uavfire.planners.lattice as lattice
    from uavfire.planners.improved_astar import ImprovedAStar
    from uavfire.problem import Problem

    rng = np.random.default_rng(3)
    occ = (rng.random((16, 100, 100)) < 0.15).astype(np.uint8)  # per-voxel arrays past lazy_zeros' 1 MB
    grid = VoxelGrid(occ, 5.0)
    ms = move_set("pitch_limited", 30.0, 2)
    tables = LatticeTables(grid, ms)
    free = np.argwhere(occ == 0)[:, ::-1]
    queries = [tuple(tuple(int(c) for c in v) for v in free[rng.choice(len(free), 2, replace=False)])
               for _ in range(4)]
    improved = dict(a0=1.0, b0=0.0, a1=0.5, b1=11.5, reduced=True, cone_deg=135.0, penalty_cells=50.0,
                    last_arrival_s=20.0, h_now=True)

    def run_all(buf):
        return [lattice_search(tables, buf, s, t, UAVSpec(), max_yaw_deg=90.0, **kw)
                for s, t in queries for kw in ({}, improved)]

    monkeypatch.setattr(lattice, "EXACT_HEAP_START", 4)  # the heap grows, so the release drops it
    buf = lattice_buffers(tables)
    first = run_all(buf)
    arrays = {name: buf.__dict__[name] for name in ("word", "g", "gword", "ggt")}
    assert all(isinstance(a.base.obj, lattice.mmap.mmap) for a in arrays.values())  # lazily mapped
    assert all(a.any() for a in arrays.values()) and "heap" in buf.__dict__
    buf.release()
    assert not any(a.any() for a in arrays.values()) and "heap" not in buf.__dict__
    again = run_all(buf)
    fresh = run_all(lattice_buffers(tables))
    for got, want, before in zip(again, fresh, first):
        assert got[:4] == want[:4] == before[:4]
        assert np.array_equal(got[4], want[4]) and np.array_equal(got[4], before[4])
    assert sum(r[0] == KernelCode.OK for r in fresh) >= 4

    monkeypatch.setattr(lattice, "RELEASE_EXPANSIONS", 0)
    monkeypatch.setattr(lattice, "RELEASE_RSS_MB", 0.0)
    planner = ImprovedAStar()
    s, t = queries[0]
    r = planner.plan(Problem(grid, s, t, UAVSpec(), motion=ms))
    assert r.ok and not planner._lattice._buf.gword.any()  # released after the query
    r2 = planner.plan(Problem(grid, s, t, UAVSpec(), motion=ms))
    assert r2.ok and np.array_equal(r2.path, r.path) and r2.iterations == r.iterations
