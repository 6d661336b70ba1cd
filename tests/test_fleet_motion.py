"""The fleet layer under the pitch-limited motion model (issue 10): legal moves, separation.

Legality is checked against the slow reference of the move set (``naive_motion``:
the primitive offsets within the pitch limit, their sampled sweeps, the exempt
vertical columns), separation against the brute-force distance of ``naive_fleet``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hypothesis import given, settings
from hypothesis import strategies as st

from naive_fleet import naive_min_separation, naive_segment_cover
from naive_motion import dijkstra_cost, legal, pitch_moves
from reference import move_time_s
from uavfire.fleet import (FleetConfig, Reservations, check_separation, plan_fleet, required_radius_m,
                           resolve_conflicts, sipp_plan)
from uavfire.fleet.reservations import segment_cover
from uavfire.grid import VoxelGrid
from uavfire.motion import move_set
from uavfire.planners.astar import AStar
from uavfire.problem import Status
from uavfire.uav import UAVSpec

UAV = UAVSpec()
D_MIN = 5.0
PITCH = 30.0
MS = move_set("pitch_limited", PITCH, 2)
MOVES = pitch_moves(PITCH, 2)


def assert_legal(occ, vox, top_z=None):
    """Every move of ``vox`` is a pitch-limited move with a free sweep; vertical ones only
    in the take-off column (up to ``top_z``) or in the goal's column."""
    vox = np.asarray(vox)
    base, goal = tuple(vox[0]), tuple(vox[-1])
    top = math.inf if top_z is None else top_z
    for a, b in zip(vox[:-1], vox[1:]):
        d = tuple(int(c) for c in b - a)
        assert d in MOVES, f"move {d} from {tuple(a)} is not in the pitch-limited set"
        if d[:2] == (0, 0):
            in_start = tuple(a[:2]) == base[:2] and max(a[2], b[2]) <= top
            assert in_start or tuple(a[:2]) == goal[:2], f"vertical move at {tuple(a)} outside the exempt columns"
        else:
            assert math.degrees(math.atan2(abs(d[2]), math.hypot(d[0], d[1]))) <= PITCH + 1e-9
        assert legal(occ, tuple(a), d), f"move {d} from {tuple(a)} sweeps a blocked voxel"


# -- the conflict rule on long segments -----------------------------------------------------------


@pytest.mark.parametrize("d", sorted({tuple(int(c) for c in m) for m in MS.moves}
                                     | set(itertools.product((-3, 0, 3), (-1, 2), (0, 1)))))
def test_segment_cover_reaches_every_point_of_the_segment(d):
    """Ends plus cover: every point of a centre-to-centre segment is within sqrt(3)/2 cells of a
    checked centre (the soundness condition of the conflict rule)."""
    if d == (0, 0, 0):
        return
    cover = segment_cover(d)
    centres = np.vstack([[0, 0, 0], d, cover.reshape(-1, 3)]).astype(float)
    pts = np.linspace(0.0, 1.0, 3001)[:, None] * np.asarray(d, float)
    gap = np.sqrt(((pts[:, None, :] - centres[None]) ** 2).sum(-1)).min(axis=1).max()
    assert gap <= math.sqrt(3) / 2 + 1e-12
    lo, hi = np.minimum(d, 0), np.maximum(d, 0)
    assert ((cover >= lo) & (cover <= hi)).all()  # inside the segment's box, so inside the grid
    if max(abs(c) for c in d) <= 1:
        assert len(cover) == 0  # unit moves: the ends suffice (the grid26 rule is unchanged)


@settings(max_examples=300, deadline=None)
@given(st.tuples(st.integers(-25, 25), st.integers(-25, 25), st.integers(-12, 12)))
def test_segment_cover_kernel_matches_the_exhaustive_scan(d):
    """The linear-time cover (only centres near the segment are candidates) is the cover of
    the exhaustive bounding-box scan, offset for offset -- also for RRT*'s long chords."""
    assert segment_cover(d).tolist() == naive_segment_cover(d)


@pytest.mark.parametrize("seed, step", [(0, 3), (1, 3), (2, 3), (3, 9), (4, 9)])
def test_covers_of_a_path_are_each_segments_cover_in_padded_indices(seed, step):
    """Reservations.covers: segment k owns the padded indices of its start plus each offset
    of the exhaustive cover, in order; unit moves own none. Steps up to 3 cells are looked
    up in the cover table, longer ones (step 9) computed."""
    rng = np.random.default_rng(seed)
    grid = VoxelGrid(np.zeros((12, 20, 30), np.uint8), 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    vox = np.cumsum(rng.integers(-step, step + 1, size=(15, 3)), axis=0)
    vox = np.clip(vox - vox.min(axis=0), 0, np.array([29, 19, 11]))
    px, py = grid.nx + 2, grid.ny + 2
    padded = (vox[:, 0] + 1) + px * ((vox[:, 1] + 1) + py * (vox[:, 2] + 1))
    ptr, cvox = res.covers(padded)
    assert len(ptr) == len(vox) and ptr[0] == 0
    for k in range(len(vox) - 1):
        want = [(vox[k, 0] + c[0] + 1) + px * ((vox[k, 1] + c[1] + 1) + py * (vox[k, 2] + c[2] + 1))
                for c in naive_segment_cover(tuple(int(e) for e in vox[k + 1] - vox[k]))]
        assert cvox[ptr[k]:ptr[k + 1]].tolist() == want


@pytest.mark.parametrize("seed", range(4))
def test_a_lattice_segment_near_a_flight_is_always_a_conflict(seed):
    """Whenever a timed lattice move comes closer than D_min to a reserved flight, the
    table reports a conflict -- also where both of its end voxels are free (a move of
    2 cells passing a hovering UAV)."""
    rng = np.random.default_rng(seed)
    grid = VoxelGrid(np.zeros((6, 10, 10), np.uint8), 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    hover = rng.integers(2, [8, 8, 4])
    res.insert(grid.voxel_to_world(hover[None]), [0.0], owner=0)  # hovers there for ever
    moves = [tuple(int(c) for c in m) for m in MS.moves]
    n_close = 0
    for _ in range(300):
        d = np.array(moves[rng.integers(len(moves))])
        a = rng.integers(0, [10, 10, 6])
        b = a + d
        if not ((b >= 0) & (b < [10, 10, 6])).all():
            continue
        pts = grid.voxel_to_world(np.array([a, b]))
        p = grid.voxel_to_world(hover)
        s = np.clip(((p - pts[0]) @ (pts[1] - pts[0])) / ((pts[1] - pts[0]) @ (pts[1] - pts[0])), 0, 1)
        close = np.linalg.norm(pts[0] + s * (pts[1] - pts[0]) - p) < D_MIN
        c = res.first_conflict(res.padded_of_points(pts), np.array([1.0, 2.0]), ignore=(1, 1))
        if close:
            n_close += 1
            assert c is not None, f"move {tuple(d)} from {tuple(a)} passes {tuple(hover)} unseen"
    assert n_close > 0


# -- resolve-after under pitch_limited ----------------------------------------------------------


def test_altitude_shift_ramps_within_the_pitch_limit():
    """A UAV on station for ever sits on a level route: no wait can end that, so the
    route must change altitude -- by ramps of lattice climbs, not vertical connectors."""
    grid = VoxelGrid(np.zeros((9, 9, 30), np.uint8), 5.0)
    path = np.array([(x, 4, 3) for x in range(1, 29)])
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    station = grid.voxel_to_world(np.array([[14, 4, 3]]))
    res.insert(station, [0.0], owner=0)
    tp, st, ok, msg = resolve_conflicts(grid, UAV, res, 1, path, 0.0, motion=MS)
    assert ok, msg
    assert st.n_shifts >= 1 and st.n_waits == 0
    assert_legal(grid.occ, tp.vox)
    assert not np.array_equal(tp.vox[:, 2], path[:, 2])  # the route did change altitude
    t, p = tp.trajectory(grid, UAV)
    assert check_separation([(np.array([0.0]), station), (t, p)], D_MIN, grid) == []
    assert naive_min_separation([(np.array([0.0, t[-1]]), np.vstack([station, station])), (t, p)],
                                dt=0.05) >= D_MIN - 1e-6
    # the same conflict under grid26 keeps today's vertical connectors
    tp26, st26, ok26, _ = resolve_conflicts(grid, UAV, res, 1, path, 0.0)
    assert ok26 and st26.n_shifts >= 1
    assert any(d[0] == d[1] == 0 for d in np.diff(tp26.vox, axis=0))



@pytest.mark.parametrize("corner", [False, True])
def test_a_chord_flight_is_never_shifted_by_ramps_across_its_chords(monkeypatch, corner):
    """RRT*'s flights are chords between far waypoints. Shifted, a chord is still no move of
    the set (the candidate is refused), and a single corner waypoint shifted needs ramps
    from the chord's far end: a lattice search across the chord's whole box (12 s for one
    return chord into the take-off shaft from the grid origin). Neither is searched now: a
    hover that ends is waited out, one for ever fails with the shift named, both at once."""
    from uavfire.fleet import deconflict as D

    calls = []
    real = D._search_ramp
    monkeypatch.setattr(D, "_search_ramp", lambda *a: calls.append(a) or real(*a))
    grid = VoxelGrid(np.zeros((9, 40, 60), np.uint8), 5.0)
    path = np.array([(1, 4, 3), (50, 4, 3), (50, 30, 3)])
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    where = (50, 12, 3) if corner else (25, 4, 3)  # on the second chord (the corner is the stretch) or the first
    station = grid.voxel_to_world(np.array([where, where]))
    res.insert(station, [0.0, 30.0], owner=0, hold_end_s=30.0)
    tp, st, ok, msg = resolve_conflicts(grid, UAV, res, 1, path, 0.0, motion=MS)
    assert ok, msg
    assert st.n_waits >= 1 and st.n_shifts == 0
    t, p = tp.trajectory(grid, UAV)
    assert check_separation([(np.array([0.0, 30.0]), station), (t, p)], D_MIN, grid, hold_s=0.0) == []
    res_ever = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    res_ever.insert(station[:1], [0.0], owner=0)  # on station for ever: no wait ends it
    _tp, _st, ok_ever, msg_ever = resolve_conflicts(grid, UAV, res_ever, 1, path, 0.0, motion=MS)
    assert not ok_ever and "no altitude shift" in msg_ever
    assert calls == []
    # a lattice flight along the same route still ramps round the station for ever
    lattice = np.array([(x, 4, 3) for x in range(1, 51)])
    res_line = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    res_line.insert(grid.voxel_to_world(np.array([(25, 4, 3)])), [0.0], owner=0)
    tp_l, st_l, ok_l, msg_l = resolve_conflicts(grid, UAV, res_line, 1, lattice, 0.0, motion=MS)
    assert ok_l and st_l.n_shifts >= 1 and calls, msg_l
    assert_legal(grid.occ, tp_l.vox)


def test_ramps_are_remembered_per_grid_and_equal_a_fresh_search(monkeypatch):
    """The resolution asks for the same ramps again after each wait or shift: a remembered
    ramp is the one a fresh search finds (or its None), read-only, per grid, and the memo
    empties past its bound instead of growing."""
    from uavfire.fleet import deconflict as D

    rng = np.random.default_rng(5)
    occ = (rng.random((9, 14, 30)) < 0.12).astype(np.uint8)
    grid = VoxelGrid(occ, 5.0)
    free = np.argwhere(occ == 0)[:, ::-1]  # (x, y, z)
    monkeypatch.setattr(D, "RAMP_MEMO", 6)
    pairs = [(free[i], free[j]) for i, j in rng.integers(0, len(free), size=(10, 2))]
    found = 0
    for a, b in pairs + pairs[:4]:
        got = D._ramp(grid, MS, UAV, a, b, 3)
        found += got is not None
        want = D._search_ramp(grid, MS, UAV, np.asarray(a), np.asarray(b), 3)
        assert (got is None) == (want is None)
        if got is not None:
            assert np.array_equal(got, want) and not got.flags.writeable
        assert len(D._RAMPS[grid]) <= 6
    assert found >= 4
    other = VoxelGrid(np.ones_like(occ), 5.0)  # everything blocked: no ramp, whatever is remembered
    assert D._ramp(other, MS, UAV, pairs[0][0], pairs[0][1], 3) is None


def test_a_ramp_search_does_not_keep_its_grid_alive(monkeypatch):
    """The ramp memo and the pooled ramp buffers live as long as the process (per move set, and
    the move sets are cached): they must not hold the grid they last searched, or a sweep worker
    carries the last city's planning grid (and its padded copies, about 300 MB for `large`)
    into every later job."""
    import gc
    import weakref

    from uavfire.fleet import deconflict as D

    # a pool of this test's own (another test's pool in this process was made on its grid)
    monkeypatch.setattr(D, "_RAMP_BUFFERS", weakref.WeakKeyDictionary())
    rng = np.random.default_rng(11)
    occ = (rng.random((9, 14, 30)) < 0.1).astype(np.uint8)
    grid = VoxelGrid(occ, 5.0)
    grid.padded_by(MS.pad)  # the cached padded copy goes with the grid
    free = np.argwhere(occ == 0)[:, ::-1]
    found = sum(D._ramp(grid, MS, UAV, free[i], free[j], 3) is not None
                for i, j in rng.integers(0, len(free), size=(8, 2)))
    assert found >= 1 and D._RAMP_BUFFERS.get(D._no_vertical(MS)) is not None  # the pool is in use
    alive = weakref.ref(grid)
    del grid
    gc.collect()
    assert alive() is None
    assert D._RAMP_BUFFERS[D._no_vertical(MS)].grid is None  # and the pool says so


def _max_turn_deg(vox) -> float:
    """Largest horizontal heading change between consecutive non-vertical moves (eq. 14), by hand."""
    d = np.diff(np.asarray(vox, float), axis=0)[:, :2]
    d = d[np.hypot(d[:, 0], d[:, 1]) > 0]
    worst = 0.0
    for a, b in zip(d[:-1], d[1:]):
        c = float(np.dot(a, b) / (np.hypot(*a) * np.hypot(*b)))
        worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    return worst


@pytest.mark.parametrize("seed", range(12))
def test_altitude_shift_near_a_bend_keeps_the_yaw_limit(seed):
    """A station for ever on a route that bends 90 deg: the shift's ramps join the route
    near the bend. Without the yaw check they turned 108-153 deg there (the 10 % of
    exact A* missions that ended constraint_violation in the first pitch-limited sweep)."""
    rng = np.random.default_rng(seed)
    grid = VoxelGrid(np.zeros((9, 20, 30), np.uint8), 5.0)
    y0 = int(rng.integers(3, 8))
    path = np.array([(x, y0, 3) for x in range(1, 15)] + [(14, y, 3) for y in range(y0 + 1, y0 + 10)])
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    k = int(rng.integers(15, 20))  # just past the bend
    station = grid.voxel_to_world(path[k : k + 1])
    res.insert(station, [0.0], owner=0)
    tp, st, ok, msg = resolve_conflicts(grid, UAV, res, 1, path, 0.0, motion=MS)
    assert ok, msg
    assert st.n_shifts >= 1
    assert_legal(grid.occ, tp.vox)
    assert _max_turn_deg(tp.vox) <= UAV.max_yaw_deg + 1e-9


def _city(rng, shape=(6, 18, 18), n_boxes=6):
    occ = np.zeros(shape, np.uint8)
    nz, ny, nx = shape
    for _ in range(n_boxes):
        x, y = rng.integers(3, nx - 4), rng.integers(3, ny - 4)
        w, h = rng.integers(1, 4, 2)
        occ[: rng.integers(2, nz), y : y + h, x : x + w] = 1
    occ[:, :3, :3] = 0  # the base corner
    return occ


@pytest.mark.parametrize("method", ["resolve", "sipp"])
@pytest.mark.parametrize("seed", [0, 1, 4])  # resolve: 1 and 4 resolve a conflict by an altitude shift
def test_fleet_paths_use_only_legal_moves_and_stay_separated(method, seed):
    rng = np.random.default_rng(seed)
    occ = _city(rng)
    free = np.argwhere(occ[2:5, 6:, 6:] == 0)
    z, y, x = free[rng.integers(len(free))] + [2, 6, 6]
    grid = VoxelGrid(occ, 5.0)
    cfg = FleetConfig(size=3, method=method, launch_interval_s=0.0, smooth=False)
    r = plan_fleet(grid, (1, 1, 0), (int(x), int(y), int(z)), UAV, cfg, AStar(), motion=MS, takeoff_top_z=2)
    ok = [lg for lg in r.legs if lg.ok]
    assert ok, r.message
    for lg in r.legs:
        assert lg.ok or lg.status in (Status.INFEASIBLE, Status.UNREACHABLE, Status.TIMEOUT)
    for lg in ok:
        assert_legal(occ, lg.path, top_z=2)
    assert r.violations == []
    trajs = [lg.trajectory(grid, UAV) for lg in ok]
    if len(trajs) > 1:
        assert naive_min_separation(trajs, dt=0.05) >= D_MIN - 1e-6


# -- return flights -------------------------------------------------------------------------------


def _sortie_min_separation(trajs, dt=0.05):
    """Brute force: smallest distance between two UAVs both between take-off and landing."""
    t0 = min(t[0] for t, _ in trajs)
    t1 = max(t[-1] for t, _ in trajs)
    best = math.inf
    for ts in np.arange(t0, t1 + dt, dt):
        pos = [np.array([np.interp(ts, t, p[:, k]) for k in range(3)]) for t, p in trajs if t[0] <= ts <= t[-1]]
        for a, b in itertools.combinations(pos, 2):
            best = min(best, float(np.linalg.norm(a - b)))
    return best


@pytest.mark.parametrize("motion", [None, MS], ids=["grid26", "pitch_limited"])
def test_return_flights_are_reserved_deconflicted_and_separated(motion):
    from uavfire.fleet.returns import outbound_part, sortie

    occ = np.zeros((10, 40, 40), np.uint8)
    occ[:8, 26:34, 26:34] = 1
    grid = VoxelGrid(occ, 5.0)
    # a short time on station: the first UAVs fly home while the last still fly out
    cfg = FleetConfig(size=4, launch_interval_s=2.0, on_station_s=5.0, smooth=False)
    r = plan_fleet(grid, (2, 2, 0), (24, 24, 5), UAV, cfg, AStar(), motion=motion, takeoff_top_z=2)
    assert r.ok, r.message
    for lg in r.legs:
        back = lg.back
        assert back is not None
        assert tuple(back.vox[0]) == tuple(back.vox[1]) == lg.goal and tuple(back.vox[-1]) == (2, 2, 0)
        assert lg.depart_s == pytest.approx(lg.arrival_s + cfg.on_station_s)
        assert back.takeoff_s() == pytest.approx(lg.depart_s) and back.wait_s[0] == 0.0  # no ground hold aloft
        if motion is not None:
            assert_legal(occ, back.vox[1:])
        # the return is in the table: a later flight hovering on its route meets it
        t_b, p_b = back.trajectory(grid, UAV)
        k = len(t_b) // 2
        probe = r.reservations.padded_of_points(np.vstack([p_b[k], p_b[k]]))
        other = r.reservations.new_owner("probe")
        assert r.reservations.first_conflict(probe, np.array([t_b[k] - 0.5, t_b[k] + 0.5]),
                                             ignore=(other, other)) is not None
    assert sum(lg.back_stats.n_conflicts for lg in r.legs) > 0  # returns did meet traffic
    sorties = [sortie(lg, grid, UAV) for lg in r.legs]
    assert r.violations == [] and check_separation(sorties, D_MIN, grid, hold_s=0.0) == []
    assert _sortie_min_separation(sorties) >= D_MIN - 1e-6
    for lg, (t, p) in zip(r.legs, sorties):  # a saved sortie splits back into outbound and return
        k = outbound_part(t, p)
        t_out, p_out = lg.trajectory(grid, UAV)
        assert k == len(t_out) and np.allclose(p[:k], p_out)
        assert outbound_part(t_out, p_out) == len(t_out)
    df = r.trajectories_frame(grid, UAV)
    last = df.sort_values("t_s").groupby("uav").tail(1)
    assert np.allclose(last[["x_m", "y_m", "z_m"]].to_numpy(), grid.voxel_to_world((2, 2, 0)))  # they land


def test_check_cli_lets_a_landed_uav_leave_the_airspace(tmp_path):
    """With reserved returns a trajectory ends on the pad: the UAV has landed, and the next
    one may take off there; without them the last point is the station, held."""
    import pandas as pd

    from uavfire.check import main
    from uavfire.results import ResultStore

    pad = np.array([12.5, 12.5, 2.5])
    out = np.array([40.0, 12.5, 20.0])
    a = (np.array([0.0, 5.0, 15.0, 20.0]), np.vstack([pad, out, out, pad]))  # out, on station 10 s, home
    b = (np.array([30.0, 35.0]), np.vstack([pad, out]))  # takes off from the pad after a landed
    rows = [pd.DataFrame({"run_id": "r", "seed": 0, "fire_id": f, "uav": 0, "smoothed": False, "t_s": t,
                          "x_m": p[:, 0], "y_m": p[:, 1], "z_m": p[:, 2]}) for f, (t, p) in enumerate((a, b))]
    from uavfire import schema

    for returns, expect in ((True, 0), (False, 1)):
        root = tmp_path / str(returns)
        cfg = {"fleet": {"d_min_m": 5.0, "on_station_s": 10.0, "reserve_returns": returns}}
        tables = {t: schema.frame(t, [{"run_id": "r", "fire_id": 0}], fill=True) for t in ("missions", "legs")}
        tables["trajectories"] = schema.frame("trajectories", pd.concat(rows), fill=True)
        tables["leg_traces"] = schema.frame("leg_traces")
        ResultStore(root).write_run("r", cfg, "small", "astar", tables)
        assert main([str(root), "--no-obstacles"]) == expect


# -- SIPP over the pitch-limited move set ------------------------------------------------------


def _move_time_s(d, cell_m=5.0):
    """The reference's eq. 8-9 move time (the speed envelope) for this UAV."""
    return move_time_s(d, cell_m, UAV.cruise_mps, UAV.ascent_mps, UAV.descent_mps)


@pytest.mark.parametrize("seed", range(5))
def test_sipp_on_the_lattice_without_reservations_is_time_optimal(seed):
    """Against a Dijkstra over the same move graph (eq. 8-9 envelope times, the exempt vertical columns)."""
    rng = np.random.default_rng(seed)
    occ = (rng.random((5, 11, 11)) < 0.2).astype(np.uint8)
    start, goal = (0, 0, 0), (10, 10, 4)
    occ[:, 0, 0] = 0  # the take-off column
    occ[goal[2], goal[1], goal[0]] = 0
    grid = VoxelGrid(occ, 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    code, _, tp, _ = sipp_plan(grid, start, goal, UAV, res, 0, 3.0, motion=MS, takeoff_top_z=2)
    best = dijkstra_cost(occ, start, goal, sorted(MOVES), takeoff_top_z=2, cost=_move_time_s)
    if not np.isfinite(best):
        assert code == 1 and tp is None
        return
    assert code == 0
    assert tp.arrival_times_s(grid, UAV)[-1] - 3.0 == pytest.approx(best, abs=1e-6)
    assert tp.total_wait_s == 0.0
    assert_legal(occ, tp.vox, top_z=2)


def test_sipp_on_the_lattice_waits_for_a_uav_hovering_in_its_corridor():
    """A corridor 3 cells wide, a UAV hovering in its middle for 20 s: every route passes
    within D_min of it, so SIPP gives way (waits) and stays separated."""
    grid = VoxelGrid(np.zeros((1, 3, 30), np.uint8), 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    hover = grid.voxel_to_world(np.array([[15, 1, 0]]))
    res.insert(hover, [0.0], owner=0, hold_end_s=20.0)
    code, _, tp, _ = sipp_plan(grid, (0, 0, 0), (29, 2, 0), UAV, res, 1, 0.0, motion=MS)
    assert code == 0
    assert_legal(grid.occ, tp.vox)
    assert tp.total_wait_s > 0 and tp.arrival_times_s(grid, UAV)[-1] > 20.0
    pv, t, _ = tp.expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(1, 1)) is None
    a = (np.array([0.0, 20.0]), np.vstack([hover, hover]))
    assert check_separation([a, tp.trajectory(grid, UAV)], D_MIN, grid, end_s=20.0) == []


@pytest.mark.parametrize("shape, pad", [((12, 30, 25), 1), ((3, 5, 130), 2), ((20, 64, 70), 3)])
def test_small_occupancy_bitsets_are_packed_as_the_layer_loop_packs_them(shape, pad, monkeypatch):
    """Deconfliction's ramp boxes get their bitset in one packbits call; bit for bit what the
    layer-by-layer packing of large grids gives (blocked border, spare word a row)."""
    from uavfire.planners import lattice

    occ = (np.random.default_rng(sum(shape)).random(shape) < 0.3).astype(np.uint8)
    one_shot = lattice.occupancy_bits(VoxelGrid(occ), pad)
    monkeypatch.setattr(lattice, "SMALL_BITS_WORDS", 0)
    layers = lattice.occupancy_bits(VoxelGrid(occ), pad)
    assert one_shot[1] == layers[1]
    assert np.array_equal(one_shot[0], layers[0])
    bits = np.unpackbits(one_shot[0].view(np.uint8), bitorder="little").reshape(shape[0] + 2 * pad,
                                                                               shape[1] + 2 * pad, -1)
    assert (bits[pad:-pad, pad:-pad, pad:pad + shape[2]] == (occ != 0)).all()
    assert bits[:pad].all() and bits[:, :pad].all() and bits[:, :, :pad].all()


def _naive_path_legal(occ, vox, lo, hi, moves, vertical_anywhere, base, goal, top):
    """The rule of Motion.path_legal written out: waypoints lo..hi inside and free, every move
    from lo - 1 to hi a hover on a free voxel or a move of the set with a free sweep
    (naive_motion.legal), vertical ones only in the goal's column or the base's up to top."""
    nz, ny, nx = occ.shape
    n = len(vox)
    for i in range(lo, hi + 1):
        x, y, z = (int(c) for c in vox[i])
        if not (0 <= x < nx and 0 <= y < ny and 0 <= z < nz) or occ[z, y, x]:
            return False
    for i in range(max(lo - 1, 0), min(hi, n - 2) + 1):
        v = tuple(int(c) for c in vox[i])
        d = tuple(int(vox[i + 1][k]) - v[k] for k in range(3))
        if d == (0, 0, 0):
            if occ[v[2], v[1], v[0]]:
                return False
            continue
        if d not in moves:
            return False
        if d[0] == d[1] == 0 and not vertical_anywhere:
            in_goal = v[:2] == tuple(goal[:2])
            in_base = v[:2] == tuple(base[:2]) and (top is None or max(v[2], v[2] + d[2]) <= top)
            if not (in_goal or in_base):
                return False
        if not legal(occ, v, d):
            return False
    return True


@pytest.mark.parametrize("seed", range(30))
def test_path_legality_kernel_equals_the_written_out_rule(seed):
    """Motion.path_legal (one jitted pass over the move set's flat tables) against the rule
    written out with the slow move reference, on random walks of set moves, hovers,
    verticals in and out of the exempt columns, non-moves and steps out of the grid."""
    from uavfire.fleet.deconflict import Motion

    rng = np.random.default_rng(1200 + seed)
    anywhere = seed % 3 == 0
    ms = move_set("pitch_limited", [30.0, 45.0][seed % 2], 1 + seed % 2, "anywhere" if anywhere else "columns")
    moves = pitch_moves(ms.max_pitch_deg, ms.reach)
    occ = (rng.random((6, 12, 12)) < [0.0, 0.05, 0.15][seed % 3]).astype(np.uint8)
    mv = sorted(moves)
    n_true = 0
    for _ in range(40):
        n = int(rng.integers(2, 12))
        v = [np.array([int(rng.integers(0, 12)), int(rng.integers(0, 12)), int(rng.integers(0, 6))])]
        for _ in range(n - 1):
            r = rng.random()
            d = (0, 0, 0) if r < 0.05 else (tuple(rng.integers(-3, 4, 3)) if r < 0.15 else mv[rng.integers(len(mv))])
            v.append(v[-1] + np.array(d))
        vox = np.array(v, np.int64)
        if rng.random() < 0.3:  # a vertical climb in the base's column, as at take-off
            vox[1] = vox[0] + (0, 0, 1)
        top = None if rng.random() < 0.5 else int(rng.integers(0, 6))
        mo = Motion.of(ms, vox, top)
        lo = int(rng.integers(0, n))
        hi = int(rng.integers(lo, n))
        want = _naive_path_legal(occ, vox, lo, hi, moves, anywhere, mo.base, mo.goal, top)
        assert mo.path_legal(VoxelGrid(occ, 5.0), vox, lo, hi) == want, (vox.tolist(), lo, hi, top)
        n_true += want
    assert 0 < n_true < 40 or seed % 3 == 0  # both answers come up (an empty grid may be all legal)
