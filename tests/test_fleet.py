"""Fleet: reservations vs a brute-force list, conflict resolution, the fleet API, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from naive_fleet import NaiveReservations, naive_first_conflict, naive_min_separation, numpy_arrivals, numpy_expanded
from uavfire.config import compose, resolve
from uavfire.errors import ConfigError
from uavfire.fleet import (FleetConfig, Reservations, TimedPath, check_separation, plan_fleet,
                           required_radius_m, resolve_conflicts)
from uavfire.fleet.reservations import segment_cover
from uavfire.grid import VoxelGrid
from uavfire.planners.astar import AStar
from uavfire.problem import Problem, Status
from uavfire.uav import UAVSpec

UAV = UAVSpec()
D_MIN = 5.0


def open_grid(nx=20, ny=20, nz=8, cell=5.0):
    return VoxelGrid(np.zeros((nz, ny, nx), np.uint8), cell)


def timed(grid, vox, t0=0.0, wait=None):
    vox = np.asarray(vox, np.int64)
    return TimedPath(vox, np.zeros(len(vox)) if wait is None else wait, t0)


def line(a, b):
    """Voxels of a straight axis/diagonal line from a to b (inclusive)."""
    a, b = np.asarray(a), np.asarray(b)
    n = int(np.abs(b - a).max())
    return np.array([a + np.round((b - a) * k / n).astype(int) for k in range(n + 1)], np.int64)


# -- reservations vs the brute-force list -------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reservation_queries_match_naive(seed):
    rng = np.random.default_rng(seed)
    grid = open_grid(8, 7, 5)
    radius = required_radius_m(D_MIN, grid.cell_m)
    res = Reservations(grid, radius, capacity=16)  # tiny: forces growth and rehashing
    naive = NaiveReservations(grid.shape, grid.cell_m, radius)
    for owner in range(3):
        walk = [rng.integers(0, [8, 7, 5])]
        for _ in range(6):
            walk.append(np.clip(walk[-1] + rng.integers(-1, 2, 3), 0, [7, 6, 4]))
        pts = grid.voxel_to_world(np.array(walk))
        t = np.concatenate([[owner * 3.0], owner * 3.0 + np.cumsum(rng.uniform(0.2, 2.0, len(walk) - 1))])
        hold = np.inf if owner == 0 else t[-1] + 5.0
        res.insert(pts, t, owner, hold)
        naive.insert(pts.tolist(), t.tolist(), owner, hold)
    for _ in range(200):
        n = rng.integers(2, 6)
        # unit steps (or hovering): their ends are their whole cover, as in the naive rule
        q = [rng.integers(0, [8, 7, 5])]
        for _ in range(n - 1):
            q.append(np.clip(q[-1] + rng.integers(-1, 2, 3), 0, [7, 6, 4]))
        qt = np.sort(rng.uniform(0.0, 25.0, n))
        ign = int(rng.integers(-1, 3))
        expect = naive_first_conflict(naive, [tuple(v) for v in q], qt.tolist(), ignore=(ign,))
        c = res.first_conflict(res.padded_of_points(grid.voxel_to_world(np.array(q))), qt, ignore=(ign, ign))
        assert (c.segment if c else -1) == expect
    # every reserved (voxel, owner) pair is known to both, with the same covered times
    for v in {w for (w, *_rest) in naive.items}:
        got = res.intervals(v)
        for lo, hi, o in got:
            assert naive.reserved(v, lo + 1e-9, min(hi, lo + 1e-3), ignore=())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_forgetting_ended_flights_changes_no_later_answer(seed):
    """After forget_before(t) the table answers every query that starts at t or later as
    before (conflict, owner, lo, hi), keeps each voxel's live intervals in order, and
    drops exactly the intervals that ended by t; snapshots of it restore alike."""
    rng = np.random.default_rng(seed)
    grid = open_grid(10, 9, 5)
    radius = required_radius_m(D_MIN, grid.cell_m)
    full = Reservations(grid, radius, capacity=16)
    pruned = Reservations(grid, radius, capacity=16)
    for owner in range(60):  # flights spread over time, some holding their station for good
        t0 = owner * 2.0
        walk = [rng.integers(0, [10, 9, 5])]
        for _ in range(8):
            walk.append(np.clip(walk[-1] + rng.integers(-1, 2, 3), 0, [9, 8, 4]))
        pts = grid.voxel_to_world(np.array(walk))
        t = t0 + np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 2.0, len(walk) - 1))])
        hold = np.inf if owner % 17 == 0 else t[-1] + 3.0
        for r in (full, pruned):
            r.insert(pts, t, owner, hold)
    cut = 80.0
    dead = sum(hi <= cut for v in np.ndindex(5, 9, 10) for (_lo, hi, _o) in full.intervals(v[::-1]))
    before = pruned.n_intervals
    snap = pruned.copy()
    assert pruned.forget_before(cut) == dead > 0
    assert pruned.n_intervals == before - dead
    for v in np.ndindex(5, 9, 10):
        x = v[::-1]
        assert pruned.intervals(x) == [iv for iv in full.intervals(x) if iv[1] > cut]
    for table in (pruned, snap):
        for _ in range(300):
            q = [rng.integers(0, [10, 9, 5])]
            for _ in range(int(rng.integers(1, 6))):
                q.append(np.clip(q[-1] + rng.integers(-1, 2, 3), 0, [9, 8, 4]))
            qt = np.sort(rng.uniform(cut, 140.0, len(q)))
            vq = table.padded_of_points(grid.voxel_to_world(np.array(q)))
            ign = int(rng.integers(-1, 60))
            assert table.first_conflict(vq, qt, ignore=(ign, ign)) == full.first_conflict(vq, qt, ignore=(ign, ign))
    pruned.restore(snap)  # the snapshot from before the compaction
    assert pruned.n_intervals == before


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tube_bound_counts_at_least_every_reserved_voxel(seed):
    """The per-segment capacity bound of an insert is never below the voxels it reserves
    (counted by brute force over the grid), for long chords, short moves and hovers."""
    from uavfire.fleet.reservations import _tube_bound

    rng = np.random.default_rng(seed)
    grid = open_grid(24, 22, 9, cell=4.0)
    centres = grid.voxel_to_world(np.stack(np.meshgrid(*(np.arange(n) for n in (24, 22, 9)), indexing="ij"),
                                           -1).reshape(-1, 3))
    for _ in range(60):
        radius = float(rng.uniform(0.5, 3.0)) * grid.cell_m
        a = rng.uniform(-8.0, [104.0, 96.0, 44.0])
        b = a if rng.random() < 0.2 else (a + rng.normal(0.0, 2.0, 3) if rng.random() < 0.3
                                          else rng.uniform(-8.0, [104.0, 96.0, 44.0]))
        d = b - a
        ll = float(d @ d)
        s = np.clip(((centres - a) @ d) / ll, 0.0, 1.0) if ll > 0 else np.zeros(len(centres))
        count = int((np.linalg.norm(a + s[:, None] * d - centres, axis=1) <= radius).sum())
        assert _tube_bound(*a, *b, radius, grid.cell_m, 10**9) >= count
        assert _tube_bound(*a, *b, radius, grid.cell_m, count) == count  # never above the index box


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_an_insert_reserves_exactly_the_voxels_within_the_radius(seed):
    """The insert kernel scans each row's reachable x-range only (not a chord's whole box):
    for random segments -- long diagonals, axis-aligned and vertical ones, hovers, ends
    outside the grid -- and radii, the voxels it reserves are exactly those whose centres
    are within the radius of the segment (brute force over every centre)."""
    rng = np.random.default_rng(70 + seed)
    grid = open_grid(24, 22, 9, cell=4.0)
    idx = np.stack(np.meshgrid(*(np.arange(n) for n in (24, 22, 9)), indexing="ij"), -1).reshape(-1, 3)
    centres = grid.voxel_to_world(idx)
    for k in range(60):
        radius = float(rng.uniform(0.3, 3.0)) * grid.cell_m
        a = rng.uniform(-8.0, [104.0, 96.0, 44.0])
        kind = k % 4
        if kind == 0:
            b = rng.uniform(-8.0, [104.0, 96.0, 44.0])  # a long chord, any direction
        elif kind == 1:
            b = a.copy()
            b[int(rng.integers(3))] += float(rng.uniform(-60.0, 60.0))  # along one axis (vertical too)
        elif kind == 2:
            b = a.copy()  # a hover
        else:
            b = grid.voxel_to_world(rng.integers(0, [24, 22, 9], (1, 3)))[0]  # to a voxel centre
            a = b + grid.cell_m * rng.integers(-3, 4, 3)
        d = b - a
        ll = float(d @ d)
        s = np.clip(((centres - a) @ d) / ll, 0.0, 1.0) if ll > 0 else np.zeros(len(centres))
        want = {tuple(v) for v in idx[np.linalg.norm(a + s[:, None] * d - centres, axis=1) <= radius]}
        res = Reservations(grid, radius, capacity=16)
        res.insert(np.array([a, b]), [0.0, 3.0], owner=0, hold_end_s=3.0)
        got = {tuple(v) for v in idx if res.intervals(tuple(v))}
        assert got == want


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_long_chords_grow_the_table_by_their_tubes(seed):
    """RRT*-like flights (long chords across the grid) reserve what the brute-force list
    reserves, whether the table grows in the middle of a flight (tiny capacity) or never
    (ample capacity), and its hash is sized by the voxels reserved, not by the chords'
    bounding boxes (a box grows with the cube of a diagonal chord's length)."""
    rng = np.random.default_rng(seed)
    grid = open_grid(40, 36, 10)
    radius = required_radius_m(D_MIN, grid.cell_m)
    tiny = Reservations(grid, radius, capacity=16)
    ample = Reservations(grid, radius, capacity=1 << 16)
    naive = NaiveReservations(grid.shape, grid.cell_m, radius)
    hi = np.array([200.0, 180.0, 50.0])
    for owner in range(4):
        pts = rng.uniform(0.0, hi, (int(rng.integers(2, 6)), 3))
        pts[0], pts[-1] = [2.5, 2.5, 2.5], hi - 2.5  # corner to corner: one box is the whole grid
        t = owner * 10.0 + np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1) / 10.0)])
        hold = np.inf if owner == 0 else t[-1] + 30.0
        for r in (tiny, ample):
            r.insert(pts, t, owner, hold)
        naive.insert(pts.tolist(), t.tolist(), owner, hold)
    assert tiny.n_voxels == ample.n_voxels and tiny.n_intervals == ample.n_intervals
    per = {}
    for v, lo, hi_s, o in naive.items:
        per.setdefault(v, []).append((lo, hi_s, o))
    assert len(per) == tiny.n_voxels
    for v, ivs in per.items():
        assert tiny.intervals(v) == ample.intervals(v)
        got = tiny.intervals(v)
        for o in {iv[2] for iv in ivs}:  # per owner: the list's intervals, touching ones merged
            merged = []
            for lo, hi_s, _o in sorted(iv for iv in ivs if iv[2] == o):
                if merged and lo <= merged[-1][1]:
                    merged[-1][1] = max(merged[-1][1], hi_s)
                else:
                    merged.append([lo, hi_s])
            # the windows are roots of the same quadratic in the same order: equal up to an ulp
            mine = sorted([lo, hi_s] for lo, hi_s, oo in got if oo == o)
            assert len(mine) == len(merged)
            np.testing.assert_allclose(np.array(mine).reshape(-1, 2), np.array(merged).reshape(-1, 2), rtol=1e-13)
    assert tiny.keys.size <= 8 * tiny.n_voxels  # 3.1-3.4x here; 25x when sized by the boxes
    assert tiny.lo_s.size <= 8 * tiny.n_intervals


def _positions(t_s, p_m, at_s):
    """Positions of a flight (linear between its points, holding its last point after) at times ``at_s``."""
    return np.stack([np.interp(at_s, t_s, p_m[:, k]) for k in range(3)], axis=1)


def _chord_flight(grid, rng, t0, n_pts):
    """A flight of long chords between random voxel centres at cruise speed, with random hovers."""
    nz, ny, nx = grid.shape
    vox = rng.integers(0, [nx, ny, nz], (n_pts, 3))
    pts = grid.voxel_to_world(vox)
    t, p = [t0], [pts[0]]
    for a, b in zip(pts[:-1], pts[1:]):
        if rng.random() < 0.3:  # hover a while
            t.append(t[-1] + float(rng.uniform(0.5, 4.0)))
            p.append(a)
        t.append(t[-1] + float(np.linalg.norm(b - a)) / UAV.cruise_mps)
        p.append(b)
    return vox, np.array(t), np.array(p)


def _whole_span_holds(grid, flights, radius):
    """The rule before the windows, by brute force: each flight holds every voxel whose centre
    is within ``radius`` of a segment for that segment's whole span, and its last point's
    for ever after. Returns ``{voxel: [(lo, hi), ...]}``."""
    nz, ny, nx = grid.shape
    idx = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    centres = grid.voxel_to_world(idx)
    held = {}
    for t, p in flights:
        spans = [(p[k], p[k + 1], t[k], t[k + 1]) for k in range(len(t) - 1)] + [(p[-1], p[-1], t[-1], np.inf)]
        for a, b, lo, hi in spans:
            d = b - a
            ll = float(d @ d)
            s = np.clip(((centres - a) @ d) / ll, 0.0, 1.0) if ll > 0 else np.zeros(len(centres))
            for v in idx[np.linalg.norm(a + s[:, None] * d - centres, axis=1) <= radius]:
                held.setdefault(tuple(v), []).append((lo, hi))
    return held


def _whole_span_refuses(held, vox, t) -> bool:
    """Whether the rule before the windows refuses a timed voxel sequence: a voxel of a segment
    (its ends and its cover) held at any time of the segment's span."""
    for k in range(len(vox) - 1):
        a = tuple(int(c) for c in vox[k])
        cover = [a, tuple(int(c) for c in vox[k + 1])]
        offsets = segment_cover(tuple(int(c) for c in vox[k + 1] - vox[k]))
        cover += [tuple(int(c) for c in vox[k] + off) for off in offsets]
        if any(lo < t[k + 1] and t[k] < hi for v in cover for lo, hi in held.get(v, ())):
            return True
    return False


@pytest.mark.parametrize("seed", range(4))
def test_conflict_free_chords_keep_the_separation(seed):
    """The soundness of the windows (reservations' docstring): a query of long chords (RRT*-like,
    each voxel checked only while the chord is near it) that meets no reservation stays at
    least D_min from every reserved flight at every moment, sampled finely; and the windows
    are not the whole span: some queries pass that the whole-span rule refuses."""
    rng = np.random.default_rng(40 + seed)
    grid = open_grid(30, 24, 6)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    flights = []
    for owner in range(3):
        _, t, p = _chord_flight(grid, rng, float(rng.uniform(0.0, 10.0)), 4)
        res.insert(p, t, owner)  # then on station for ever
        flights.append((t, p))
    held = _whole_span_holds(grid, flights, res.radius_m)
    passed = refused_by_whole = 0
    for _ in range(150):
        vox, t, p = _chord_flight(grid, rng, float(rng.uniform(0.0, 30.0)), int(rng.integers(2, 5)))
        pv = res.padded_of_points(p)
        if res.first_conflict(pv, t, ignore=(50, 50)) is not None:
            continue
        passed += 1
        refused_by_whole += _whole_span_refuses(held, grid.world_to_voxel(p), t)
        at = np.linspace(t[0], t[-1], 4000)
        mine = _positions(t, p, at)
        for ft, fp in flights:
            live = at >= ft[0]
            if live.any():
                assert np.linalg.norm(mine[live] - _positions(ft, fp, at[live]), axis=1).min() >= D_MIN - 1e-6
    assert passed >= 20 and refused_by_whole >= 5


def test_a_long_chord_holds_the_take_off_column_only_while_near_it():
    """Two UAVs climb the same take-off column and fly nearly the same 250 m chord, the second launched
    2 s after the first: it waits about the time the first needs to clear the column top (a
    second or two), not the chord's 11 s as when each voxel was held for a whole segment; and
    the two stay separated throughout."""
    grid = open_grid(60, 12, 6)
    path = np.array([(1, 1, 0), (1, 1, 3), (51, 6, 3)], np.int64)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    first = timed(grid, path)
    t_a, p_a = first.trajectory(grid, UAV)
    res.insert(p_a, t_a, owner=0, hold_end_s=t_a[-1] + 60.0)
    chord_s = t_a[-1] - t_a[1]
    assert chord_s > 10.0
    other = path.copy()
    other[-1, 1] = 10  # its own station, 20 m from the first's
    tp, st, ok, msg = resolve_conflicts(grid, UAV, res, 1, other, 2.0)
    assert ok, msg
    assert 0.0 < st.wait_s < 3.0 < chord_s
    trajs = [(t_a, p_a), tp.trajectory(grid, UAV)]
    assert naive_min_separation(trajs, dt=0.01) >= D_MIN - 1e-6


def test_reservation_radius_guarantees_separation():
    """A segment passing just outside the reserved tube is at least D_min from the flight."""
    grid = open_grid()
    r = required_radius_m(D_MIN, grid.cell_m)
    assert r == pytest.approx(D_MIN + 0.5 * np.sqrt(3) * grid.cell_m)
    assert required_radius_m(D_MIN, grid.cell_m, 1.0) == pytest.approx(r + 0.5)


# -- resolve-after --------------------------------------------------------------------------------


def _crossing(grid):
    """A flies east along y=10, B north along x=10; both reach (10, 10) at the same time."""
    a = line((2, 10, 3), (18, 10, 3))
    b = line((10, 2, 3), (10, 18, 3))
    return a, b


def test_crossing_flights_are_separated_and_pass_the_check():
    grid = open_grid()
    a, b = _crossing(grid)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    ta = timed(grid, a)
    t_a, p_a = ta.trajectory(grid, UAV)
    res.insert(p_a, t_a, owner=0)
    # without resolution B would collide
    tb0 = timed(grid, b)
    pv, t, _ = tb0.expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(1, 1)) is not None
    assert check_separation([(t_a, p_a), tb0.trajectory(grid, UAV)], D_MIN)
    tp, st, ok, msg = resolve_conflicts(grid, UAV, res, 1, b, 0.0)
    assert ok, msg
    assert st.n_waits + st.n_shifts >= 1 and st.n_conflicts >= 1
    pv, t, _ = tp.expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(1, 1)) is None
    trajs = [(t_a, p_a), tp.trajectory(grid, UAV)]
    assert check_separation(trajs, D_MIN, grid) == []
    assert naive_min_separation(trajs, dt=0.02) >= D_MIN - 1e-6


def test_resolution_picks_the_earlier_arrival():
    """Where only a wait works (no room to climb), a wait it is; the alternative is not cheaper."""
    grid = open_grid(nz=1)
    a, b = _crossing(grid)
    a[:, 2] = 0
    b[:, 2] = 0
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    t_a, p_a = timed(grid, a).trajectory(grid, UAV)
    res.insert(p_a, t_a, owner=0)
    tp, st, ok, msg = resolve_conflicts(grid, UAV, res, 1, b, 0.0)
    assert ok, msg
    assert st.n_shifts == 0 and st.n_waits >= 1 and st.wait_s > 0
    assert check_separation([(t_a, p_a), tp.trajectory(grid, UAV)], D_MIN) == []


def _corridor_grid():
    """Two rooms (x 0-5 and 14-19) joined by a corridor 1 voxel wide and 4 high."""
    occ = np.ones((6, 11, 20), np.uint8)
    occ[:, :, 0:6] = 0
    occ[:, :, 14:20] = 0
    occ[0:4, 5, 6:14] = 0
    return VoxelGrid(occ, 5.0)


def test_head_on_conflict_in_a_corridor_resolves():
    grid = _corridor_grid()
    planner = AStar()
    pa = planner.plan(Problem(grid, (1, 2, 0), (18, 8, 0), UAV))
    pb = planner.plan(Problem(grid, (18, 2, 0), (1, 8, 0), UAV))
    assert pa.ok and pb.ok
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    t_a, p_a = timed(grid, pa.path).trajectory(grid, UAV)
    res.insert(p_a, t_a, owner=0)
    pv, t, _ = timed(grid, pb.path).expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(1, 1)) is not None  # head-on as planned
    tp, st, ok, msg = resolve_conflicts(grid, UAV, res, 1, pb.path, 0.0)
    assert ok, msg
    trajs = [(t_a, p_a), tp.trajectory(grid, UAV)]
    assert check_separation(trajs, D_MIN, grid) == []
    assert naive_min_separation(trajs, dt=0.02) >= D_MIN - 1e-6


# -- the fleet API ----------------------------------------------------------------------------------


def _fire_grid():
    occ = np.zeros((10, 40, 40), np.uint8)
    occ[:8, 26:34, 26:34] = 1  # the burning building
    return VoxelGrid(occ, 5.0)


@pytest.mark.parametrize("method", ["resolve", "sipp"])
def test_eight_uavs_to_one_fire_stay_separated(method):
    grid = _fire_grid()
    cfg = FleetConfig(size=8, method=method, launch_interval_s=2.0)
    r = plan_fleet(grid, (2, 2, 0), (24, 24, 5), UAV, cfg, AStar())
    assert r.status is Status.OK, r.message
    assert len(r.legs) == 8 and all(lg.ok for lg in r.legs)
    goals = {tuple(g) for g in r.goals}
    assert len(goals) == 8
    assert r.violations == [] and r.smoothed_violations == []
    grid_trajs = [lg.trajectory(grid, UAV) for lg in r.legs]
    assert naive_min_separation(grid_trajs, dt=0.05) >= D_MIN - 1e-6
    flown = [lg.trajectory(grid, UAV, smoothed=lg.smoothed_used) for lg in r.legs]
    assert check_separation(flown, D_MIN, grid) == []
    assert r.arrival_s == pytest.approx(max(lg.arrival_s for lg in r.legs))
    assert all(lg.takeoff_s >= lg.ready_s for lg in r.legs)
    df = r.trajectories_frame(grid, UAV)
    assert set(df.columns) >= {"uav", "smoothed", "t_s", "x_m", "y_m", "z_m"}
    assert set(df["uav"]) == set(range(8))


def test_sipp_never_arrives_later_than_resolve_after():
    """Same priority order, same reservations of the flights before: SIPP <= resolve-after."""
    grid = _fire_grid()
    cfg = FleetConfig(size=6, method="resolve", smooth=False, launch_interval_s=0.0)
    r = plan_fleet(grid, (2, 2, 0), (24, 24, 5), UAV, cfg, AStar())
    assert r.ok, r.message
    from uavfire.fleet import sipp_plan
    res = Reservations(grid, r.reservations.radius_m)
    for lg in r.legs:
        owner = res.new_owner()
        code, _, tp, _ = sipp_plan(grid, (2, 2, 0), lg.goal, UAV, res, owner, lg.ready_s)
        assert code == 0
        sipp_arrival = tp.arrival_times_s(grid, UAV)[-1]
        assert sipp_arrival <= lg.arrival_s + 1e-6
        pv, t, _ = tp.expanded(grid, UAV)
        assert res.first_conflict(pv, t, ignore=(owner, owner)) is None
        t_l, p_l = lg.trajectory(grid, UAV)
        res.insert(p_l, t_l, owner)  # the next UAV sees resolve-after's flights, as resolve-after did


@pytest.mark.parametrize("method", ["resolve", "sipp"])
def test_unresolvable_conflict_is_a_status(method):
    """Two stations within D_min of each other, the first held for good: the second can never arrive."""
    grid = open_grid()
    cfg = FleetConfig(size=2, method=method, smooth=False, on_station_s=float("inf"))
    r = plan_fleet(grid, (2, 2, 0), [(15, 15, 3), (16, 15, 3)], UAV, cfg, AStar())
    assert r.status is Status.INFEASIBLE
    assert r.legs[0].ok and r.legs[1].status is Status.INFEASIBLE
    assert r.legs[1].message and "uav 1" in r.message
    assert np.isnan(r.arrival_s)


@pytest.mark.parametrize("method", ["resolve", "sipp"])
def test_a_station_is_free_again_after_its_time_on_station(method):
    """The same two stations with 60 s on station: the second UAV waits for the first to leave."""
    grid = open_grid()
    cfg = FleetConfig(size=2, method=method, smooth=False, on_station_s=60.0)
    r = plan_fleet(grid, (2, 2, 0), [(15, 15, 3), (16, 15, 3)], UAV, cfg, AStar())
    assert r.ok, r.message
    first, second = r.legs
    assert second.arrival_s >= first.arrival_s + 60.0 - 1e-6
    assert second.delay_s > 0


def test_sipp_keeps_the_wait_budget():
    """A station held for a long but finite time: SIPP could wait it out, but not within max_wait_s."""
    grid = open_grid()
    cfg = FleetConfig(size=2, method="sipp", smooth=False, on_station_s=5000.0, max_wait_s=600.0)
    r = plan_fleet(grid, (2, 2, 0), [(15, 15, 3), (16, 15, 3)], UAV, cfg, AStar())
    assert r.legs[1].status is Status.INFEASIBLE and "fleet.max_wait_s=600.0" in r.legs[1].message


def test_reservations_carry_over_between_fires():
    grid = open_grid()
    cfg = FleetConfig(size=2, smooth=False)
    r1 = plan_fleet(grid, (2, 2, 0), (15, 15, 3), UAV, cfg, AStar())
    assert r1.ok
    n = r1.reservations.n_intervals
    r2 = plan_fleet(grid, (2, 2, 0), (15, 5, 3), UAV, cfg, AStar(), t0_s=1.0, reservations=r1.reservations)
    assert r2.ok and r2.reservations is r1.reservations and r2.reservations.n_intervals > n
    trajs = [lg.trajectory(grid, UAV) for lg in r1.legs + r2.legs]
    assert check_separation(trajs, D_MIN, grid) == []


# -- bad input ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("kw, key", [
    ({"d_min_m": 0.0}, "fleet.d_min_m"),
    ({"d_min_m": -1.0}, "fleet.d_min_m"),
    ({"size": 0}, "fleet.size"),
    ({"size": 2, "launch_times_s": [0.0, -1.0]}, "fleet.launch_times_s"),
    ({"launch_interval_s": -1.0}, "fleet.launch_interval_s"),
    ({"method": "magic"}, "fleet.method"),
    ({"availability": "sometimes"}, "fleet.availability"),
    ({"roles": ["pilot"]}, "fleet.roles"),
])
def test_bad_config_names_the_key(kw, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        FleetConfig(**kw)


def test_same_goal_twice_names_the_key():
    grid = open_grid()
    with pytest.raises(ConfigError, match=r"goal_voxel\[1\].*same goal"):
        plan_fleet(grid, (2, 2, 0), [(15, 15, 3), (15, 15, 3)], UAV, FleetConfig(size=2), AStar())


def test_negative_fire_time_names_the_key():
    with pytest.raises(ConfigError, match="t0_s"):
        plan_fleet(open_grid(), (2, 2, 0), (15, 15, 3), UAV, FleetConfig(), AStar(), t0_s=-1.0)


def test_hydra_config_composes_and_validates():
    cfg = resolve(compose(["fleet.size=8", "fleet.method=sipp"]))
    assert isinstance(cfg.fleet, FleetConfig) and cfg.fleet.size == 8 and cfg.fleet.method == "sipp"
    assert resolve(compose()).fleet == FleetConfig()  # conf/fleet/default.yaml = the dataclass defaults
    with pytest.raises(ConfigError, match=r"fleet\.d_min_m"):
        resolve(compose(["fleet.d_min_m=-5"]))


def test_timed_trajectory_repeats_each_hover_waypoint_after_its_wait():
    """A hover wait is the waypoint twice, the second time ``wait`` later; a wait at the base is a
    ground hold (take-off later, no repeat) and a wait at the last waypoint is no hover either."""
    grid = VoxelGrid(np.zeros((4, 6, 6), np.uint8), 5.0)
    vox = [(0, 0, 1), (1, 0, 1), (2, 0, 1), (3, 0, 1)]
    tp = TimedPath(vox, [4.0, 0.0, 2.5, 7.0], ready_s=10.0)
    t, p = tp.trajectory(grid, UAV)
    step = 5.0 / UAV.cruise_mps
    want_t = [14.0, 14.0 + step, 14.0 + 2 * step, 14.0 + 2 * step + 2.5, 14.0 + 3 * step + 2.5]
    assert np.allclose(t, want_t)
    assert [tuple(grid.world_to_voxel(q)) for q in p] == [vox[0], vox[1], vox[2], vox[2], vox[3]]


@pytest.mark.parametrize("seed", range(16))
def test_stand_off_goals_match_the_slow_greedy(seed):
    """assign_goals (a small box first, the whole search box when the small one cannot decide)
    gives the goals of the slow greedy over the whole box, or fails when it finds too few."""
    from naive_fleet import naive_stand_off_goals
    from uavfire.fleet.goals import assign_goals

    rng = np.random.default_rng(seed)
    occ = np.zeros((8, 16, 16), np.uint8)
    for _ in range(rng.integers(0, 4)):
        x, y = rng.integers(0, 14), rng.integers(0, 14)
        occ[: rng.integers(1, 7), y : y + rng.integers(1, 4), x : x + rng.integers(1, 4)] = 1
    # no-fly voxels: neither free nor buildings; dense ones push many goals far out, into the
    # small box's corners beyond its half-width, where the small box alone cannot decide
    occ[rng.random(occ.shape) < (0.05, 0.3, 0.6)[seed % 3]] = 2
    grid = VoxelGrid(occ, 5.0)
    free = np.argwhere(occ == 0)[:, ::-1]
    for _ in range(30):
        goal = tuple(int(c) for c in free[rng.integers(len(free))])
        base = tuple(int(c) for c in free[rng.integers(len(free))]) if rng.random() < 0.7 else None
        n, sep, cells = int(rng.integers(2, 9)), float(rng.uniform(4.0, 30.0)), int(rng.choice([3, 16, 16]))
        want = naive_stand_off_goals(occ.tolist(), 5.0, goal, n, sep, 5.0, base, cells)
        if want is None:
            with pytest.raises(ConfigError, match="fleet.size"):
                assign_goals(grid, goal, n, sep, 5.0, base=base, search_cells=cells)
        else:
            got = assign_goals(grid, goal, n, sep, 5.0, base=base, search_cells=cells)
            assert [tuple(int(c) for c in v) for v in got] == want, (goal, n, sep, cells, base)


@pytest.mark.parametrize("seed", range(12))
def test_expanded_and_arrivals_equal_the_numpy_reference_to_the_bit(seed):
    """TimedPath's jitted arrivals and expanded entries against the whole-array numpy code:
    equal to the bit (the conflict checks compare these times), on random voxel walks with
    hover waits, ground holds, odd origins and cell sizes, single waypoints and every hold."""
    rng = np.random.default_rng(900 + seed)
    n = int(rng.integers(1, 40)) if seed else 1
    vox = np.cumsum(rng.integers(-2, 3, size=(n, 3)), axis=0) + 50
    wait = np.where(rng.random(n) < 0.3, rng.random(n) * 20.0, 0.0)
    origin = tuple(rng.normal(0.0, 1e3, 3)) if seed % 2 else (0.0, 0.0, 0.0)
    cell = [5.0, 2.5, 3.7, 1.1][seed % 4]
    grid = VoxelGrid(np.zeros((120, 110, 130), np.uint8), cell, origin)
    uav = UAVSpec(cruise_mps=float(rng.uniform(5, 30)), ascent_mps=float(rng.uniform(1, 8)),
                  descent_mps=float(rng.uniform(1, 8)))
    tp = TimedPath(vox, wait, float(rng.uniform(0, 1e4)))
    arr = numpy_arrivals(vox, wait, tp.ready_s, origin, cell, uav.cruise_mps, uav.ascent_mps, uav.descent_mps)
    assert np.array_equal(tp.arrival_times_s(grid, uav), arr)
    for hold in (np.inf, 0.0, 7.5):
        got = tp.expanded(grid, uav, hold)
        want = numpy_expanded(vox, wait, arr, hold, grid.nx, grid.ny)
        for g, w in zip(got, want):
            assert g.dtype == w.dtype and np.array_equal(g, w)
