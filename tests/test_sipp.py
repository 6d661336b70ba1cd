"""SIPP: optimal without reservations (vs naive_fleet.min_flight_time_s, heapq Dijkstra over eq. 9 move times), waits
when a window is reserved, conflict-free, statuses; with random traffic, the earliest arrival of the slow SIPP of
naive_sipp.py (both move sets; the lattice's conflict cover is reservations.segment_cover, the rule itself, tested on
its own in test_fleet_motion.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from naive_fleet import NaiveReservations, min_flight_time_s, naive_first_conflict, naive_min_separation
from naive_motion import legal
from naive_sipp import sipp_earliest_arrival
from reference import GRID26, box_free, move_time_s, path_is_legal
from uavfire.fleet import Reservations, TimedPath, check_separation, required_radius_m, sipp_plan
from uavfire.fleet.reservations import segment_cover
from uavfire.fleet.sipp import _buffers
from uavfire.grid import VoxelGrid
from uavfire.motion import move_set
from uavfire.planners.common import KernelCode
from uavfire.uav import UAVSpec
from uavfire.validity import turns_deg

UAV = UAVSpec()
#: no yaw limit (eq. 14): the plain SIPP the earliest-arrival reference states
UAV_ANY_TURN = dataclasses.replace(UAV, max_yaw_deg=180.0)
D_MIN = 5.0


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_sipp_without_reservations_is_time_optimal(seed):
    rng = np.random.default_rng(seed)
    occ = (rng.random((5, 12, 12)) < 0.25).astype(np.uint8)
    start, goal = (0, 0, 0), (11, 11, 4)
    occ[start[2], start[1], start[0]] = 0
    occ[goal[2], goal[1], goal[0]] = 0
    grid = VoxelGrid(occ, 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    code, _, tp, _ = sipp_plan(grid, start, goal, UAV, res, 0, 3.0)
    best = min_flight_time_s(occ, start, goal, grid.cell_m, UAV.cruise_mps, UAV.ascent_mps, UAV.descent_mps)
    if not np.isfinite(best):
        assert code == KernelCode.UNREACHABLE and tp is None
        return
    assert code == KernelCode.OK
    arr = tp.arrival_times_s(grid, UAV)
    assert arr[-1] - 3.0 == pytest.approx(best, abs=1e-6)
    assert tp.total_wait_s == 0.0
    assert path_is_legal(occ, tp.vox)


def test_sipp_waits_for_a_reserved_window_and_stays_separated():
    """The only corridor is crossed by an earlier flight: SIPP waits (or holds) instead of colliding."""
    occ = np.ones((1, 11, 21), np.uint8)
    occ[0, 5, :] = 0          # east-west corridor
    occ[0, :, 10] = 0         # north-south corridor crossing it
    grid = VoxelGrid(occ, 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    a = TimedPath(np.array([(10, y, 0) for y in range(0, 11)]), np.zeros(11), 1.0)
    t_a, p_a = a.trajectory(grid, UAV)
    res.insert(p_a, t_a, 0, hold_end_s=t_a[-1] + 1.0)  # leaves the grid after a second on station
    naive = NaiveReservations(grid.shape, grid.cell_m, res.radius_m)
    naive.insert(p_a.tolist(), t_a.tolist(), 0, hold_end=t_a[-1] + 1.0)
    straight = TimedPath(np.array([(x, 5, 0) for x in range(21)]), np.zeros(21), 0.0)
    pv, t, wp = straight.expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(1, 1)) is not None  # flying straight on would collide
    assert naive_first_conflict(naive, [tuple(v) for v in straight.vox[wp]], t.tolist(), ignore=(1,)) >= 0
    code, _, tp, _ = sipp_plan(grid, (0, 5, 0), (20, 5, 0), UAV, res, 1, 0.0)
    assert code == KernelCode.OK
    assert tp.total_wait_s > 0
    pv, t, wp = tp.expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(1, 1)) is None
    assert naive_first_conflict(naive, [tuple(v) for v in tp.vox[wp]], t.tolist(), ignore=(1,)) == -1
    assert path_is_legal(occ, tp.vox)
    trajs = [(t_a, p_a), tp.trajectory(grid, UAV)]
    # A vanishes after its hold: check only while both fly
    assert check_separation(trajs, D_MIN, grid, end_s=t_a[-1] + 1.0) == []
    assert naive_min_separation(trajs, dt=0.02) >= D_MIN - 1e-6


def test_sipp_statuses():
    grid = VoxelGrid(np.zeros((3, 10, 10), np.uint8), 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    code, exp, tp, _ = sipp_plan(grid, (0, 0, 0), (9, 9, 2), UAV, res, 0, 0.0, max_expansions=3)
    assert code == KernelCode.BUDGET and tp is None and exp == 3
    occ = np.zeros((3, 10, 10), np.uint8)
    occ[:, :, 5] = 1
    walled = VoxelGrid(occ, 5.0)
    res = Reservations(walled, required_radius_m(D_MIN, walled.cell_m))
    code, _, tp, _ = sipp_plan(walled, (0, 0, 0), (9, 9, 2), UAV, res, 0, 0.0)
    assert code == KernelCode.UNREACHABLE and tp is None


# -- against the slow reference, with reservations (tests/naive_sipp.py) ------------------------

PITCH = 30.0
MS = move_set("pitch_limited", PITCH, 2)


def _random_traffic(grid, rng, n_flights, owner0=0):
    """A few other flights: hovers and straight legs at random places and times, in both tables."""
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    naive = NaiveReservations(grid.shape, grid.cell_m, res.radius_m)
    nz, ny, nx = grid.shape
    for k in range(n_flights):
        a = [rng.integers(0, nx), rng.integers(0, ny), rng.integers(0, nz)]
        t0 = float(rng.uniform(0.0, 20.0))
        if rng.random() < 0.5:  # hover for a while
            pts = grid.voxel_to_world(np.array([a]))
            times = [t0]
            hold = t0 + float(rng.uniform(2.0, 30.0))
        else:  # a straight leg, then a short hover
            b = [rng.integers(0, nx), rng.integers(0, ny), rng.integers(0, nz)]
            pts = grid.voxel_to_world(np.array([a, b]))
            times = [t0, t0 + float(np.linalg.norm(pts[1] - pts[0])) / UAV.cruise_mps + 0.1]
            hold = times[-1] + float(rng.uniform(0.0, 10.0))
        res.insert(pts, times, owner0 + k, hold_end_s=hold)
        naive.insert(pts.tolist(), list(times), owner0 + k, hold_end=hold)
    return res, naive


def _windows(naive):
    by_voxel = {}
    for v, lo, hi, _owner in naive.items:
        by_voxel.setdefault(tuple(int(c) for c in v), []).append((lo, hi))
    return lambda v: by_voxel.get(tuple(v), [])


def _tau(d):
    return move_time_s(d, 5.0, UAV.cruise_mps, UAV.ascent_mps, UAV.descent_mps)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("model", ["grid26", "pitch_limited"])
def test_sipp_earliest_arrival_matches_the_reference_with_traffic(seed, model):
    """Random city blocks and random traffic: the kernel's arrival is the reference's earliest
    arrival (up to the kernel's 1e-6 s margins), and its flight conflicts with nothing."""
    rng = np.random.default_rng(100 + seed)
    occ = (rng.random((3, 9, 9)) < 0.2).astype(np.uint8)
    start, goal = (0, 0, 0), (8, 8, 2)
    occ[:, 0, 0] = 0  # the take-off column
    occ[:, 8, 8] = 0  # the goal's column
    grid = VoxelGrid(occ, 5.0)
    res, naive = _random_traffic(grid, rng, n_flights=int(rng.integers(1, 6)))
    me = 50
    ready = float(rng.uniform(0.0, 10.0))
    if model == "grid26":
        code, _, tp, _ = sipp_plan(grid, start, goal, UAV, res, me, ready)
        best = sipp_earliest_arrival(occ, start, goal, GRID26, _tau, _windows(naive), ready, box_free)
    else:
        code, _, tp, _ = sipp_plan(grid, start, goal, UAV_ANY_TURN, res, me, ready, motion=MS, takeoff_top_z=2)
        best = _naive_lattice(occ, start, goal, naive, ready, None)
    if not np.isfinite(best):
        assert code == KernelCode.UNREACHABLE and tp is None
        return
    assert code == KernelCode.OK
    arr = tp.arrival_times_s(grid, UAV)[-1]
    assert arr == pytest.approx(best, abs=1e-3)
    pv, t, wp = tp.expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(me, me)) is None
    assert naive_first_conflict(naive, [tuple(v) for v in tp.vox[wp]], t.tolist(), ignore=(me,)) == -1


def _naive_lattice(occ, start, goal, naive, ready, max_yaw_deg):
    """naive_sipp's earliest arrival on MS (take-off column up to layer 2, the goal's column)."""
    moves = [tuple(int(c) for c in d) for d in MS.moves]
    return sipp_earliest_arrival(
        occ, start, goal, moves, _tau, _windows(naive), ready, lambda o, v, d: legal(o, v, d),
        cover=lambda d: [tuple(int(c) for c in e) for e in segment_cover(d)],
        vertical_ok=lambda v, d: v[:2] == goal[:2] or (v[:2] == start[:2] and max(v[2], v[2] + d[2]) <= 2),
        max_yaw_deg=max_yaw_deg)


@pytest.mark.parametrize("yaw", [30.0, 45.0])
def test_sipp_keeps_the_yaw_limit_with_traffic(yaw):
    """Pitch-limited SIPP with a yaw limit (eq. 14) on random cities and traffic: every turn of
    its flight (vertical segments skipped, as the mission check does) is within the limit, it
    conflicts with nothing, and it arrives no earlier than the exact search over (voxel,
    interval, heading) of naive_sipp.py (the kernel keeps one parent per state: restricted,
    so possibly later or unreachable, never earlier). Some of the same legs without the
    limit do turn more sharply, so the rule is exercised."""
    uav = dataclasses.replace(UAV, max_yaw_deg=yaw)
    sharp_without = 0
    solved = 0
    for seed in range(16):
        rng = np.random.default_rng(300 + seed)
        occ = (rng.random((3, 9, 9)) < 0.2).astype(np.uint8)
        start, goal = (0, 0, 0), (8, 8, 2)
        occ[:, 0, 0] = 0
        occ[:, 8, 8] = 0
        grid = VoxelGrid(occ, 5.0)
        res, naive = _random_traffic(grid, rng, n_flights=int(rng.integers(1, 6)))
        me = 50
        ready = float(rng.uniform(0.0, 10.0))
        code0, _, tp0, _ = sipp_plan(grid, start, goal, UAV_ANY_TURN, res, me, ready, motion=MS, takeoff_top_z=2)
        if code0 == KernelCode.OK:
            sharp_without += int(np.any(turns_deg(grid.voxel_to_world(tp0.vox))[0] > yaw + 1e-9))
        code, _, tp, _ = sipp_plan(grid, start, goal, uav, res, me, ready, motion=MS, takeoff_top_z=2)
        best = _naive_lattice(occ, start, goal, naive, ready, yaw)
        if code != KernelCode.OK:
            assert code == KernelCode.UNREACHABLE and tp is None
            continue
        solved += 1
        assert np.isfinite(best)
        assert np.all(turns_deg(grid.voxel_to_world(tp.vox))[0] <= yaw + 1e-9)
        assert tp.arrival_times_s(grid, UAV)[-1] >= best - 1e-3
        assert path_is_legal(occ, tp.vox, [tuple(int(c) for c in d) for d in MS.moves], legal)
        pv, t, wp = tp.expanded(grid, UAV)
        assert res.first_conflict(pv, t, ignore=(me, me)) is None
        assert naive_first_conflict(naive, [tuple(v) for v in tp.vox[wp]], t.tolist(), ignore=(me,)) == -1
    assert solved >= 8
    assert sharp_without > 0


def test_sipp_does_not_turn_round_in_a_pocket_under_the_yaw_limit():
    """A 1-wide corridor with a dead-end pocket; another flight comes the other way. Without a
    yaw limit SIPP dodges into the pocket and turns round in it (180 deg, the paper sweep's
    constraint_violation rows before the limit was searched); at 90 deg it may not, so it
    holds on the ground until the corridor is clear, arriving later."""
    occ = np.ones((1, 11, 21), np.uint8)
    occ[0, 5, :] = 0
    occ[0, 6:9, 8] = 0  # the pocket, north of x = 8
    grid = VoxelGrid(occ, 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    a = TimedPath(np.array([(x, 5, 0) for x in range(20, -1, -1)]), np.zeros(21), 3.0)
    t_a, p_a = a.trajectory(grid, UAV)
    res.insert(p_a, t_a, 0, hold_end_s=t_a[-1])
    arrival = {}
    for yaw in (180.0, 90.0):
        uav = dataclasses.replace(UAV, max_yaw_deg=yaw)
        code, _, tp, _ = sipp_plan(grid, (0, 5, 0), (20, 5, 0), uav, res, 1, 0.0, motion=MS, takeoff_top_z=0)
        assert code == KernelCode.OK
        turns = turns_deg(grid.voxel_to_world(tp.vox))[0]
        assert turns.max() == (180.0 if yaw == 180.0 else 0.0)
        pv, t, _ = tp.expanded(grid, UAV)
        assert res.first_conflict(pv, t, ignore=(1, 1)) is None
        arrival[yaw] = tp.arrival_times_s(grid, UAV)[-1]
    assert arrival[90.0] > arrival[180.0]


def test_sipp_goal_held_until_late_arrives_right_after_it_is_free():
    """The goal is held by another UAV for 500 s (the contested experiment's slow legs: returning
    UAVs cross the stand-off voxel): the earliest arrival is just after the hold ends, the flight
    waits out of the way and conflicts with nothing. (A*-ordered SIPP must expand every state
    whose bound g + h is below that arrival to prove it: here nearly the whole grid; docs/fleet.md.)"""
    occ = np.zeros((4, 60, 60), np.uint8)
    grid = VoxelGrid(occ, 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    goal = (40, 40, 2)
    res.insert(grid.voxel_to_world(np.array([goal])), [0.0], owner=0, hold_end_s=500.0)
    code, exp, tp, _ = sipp_plan(grid, (0, 0, 0), goal, UAV, res, 1, 0.0)
    assert code == KernelCode.OK
    arr = tp.arrival_times_s(grid, UAV)[-1]
    # the goal's neighbours within the radius open at 500 s too: two unit moves after it
    assert 500.0 < arr <= 500.0 + 2 * grid.cell_m / UAV.cruise_mps + 1e-3
    assert tp.total_wait_s > 400.0
    pv, t, _ = tp.expanded(grid, UAV)
    assert res.first_conflict(pv, t, ignore=(1, 1)) is None


def test_sipp_reuses_clean_buffers_between_searches():
    """The kernel's per-voxel arrays are kept on the grid between searches: after every search
    (found, unreachable, out of budget) the voxel map and the near map are all zero again, and a
    search on a used grid gives what the same search gives on a fresh one."""
    rng = np.random.default_rng(7)
    occ = (rng.random((3, 9, 9)) < 0.2).astype(np.uint8)
    occ[:, 0, 0] = 0
    occ[:, 8, 8] = 0
    used = VoxelGrid(occ, 5.0)
    res, _ = _random_traffic(used, rng, n_flights=5)
    runs = [((8, 8, 2), 10**9), ((8, 8, 2), 5), ((4, 4, 1), 10**9)]
    walled = occ.copy()
    walled[:, 7:9, 7:9] = 1
    walled[:, 8, 8] = 0
    codes = set()
    for motion in (None, MS):
        for goal, budget in runs:
            code, exp, tp, _ = sipp_plan(used, (0, 0, 0), goal, UAV, res, 50, 1.0, budget, motion=motion, takeoff_top_z=2)
            assert not _buffers(used).vmap.any() and not _buffers(used).near.any()
            fresh = VoxelGrid(occ.copy(), 5.0)
            code2, exp2, tp2, _ = sipp_plan(fresh, (0, 0, 0), goal, UAV, res, 50, 1.0, budget, motion=motion,
                                            takeoff_top_z=2)
            assert (code, exp) == (code2, exp2)
            codes.add(code)
            assert (tp is None) == (tp2 is None)
            if tp is not None:
                assert np.array_equal(tp.vox, tp2.vox) and np.array_equal(tp.wait_s, tp2.wait_s)
        boxed = VoxelGrid(walled, 5.0)
        code, _, tp, _ = sipp_plan(boxed, (0, 0, 0), (8, 8, 2), UAV, res, 50, 1.0, motion=motion, takeoff_top_z=2)
        assert code == KernelCode.UNREACHABLE and not _buffers(boxed).vmap.any() and not _buffers(boxed).near.any()
    assert codes == {KernelCode.OK, KernelCode.BUDGET}


def test_sipp_drops_its_buffers_past_the_memory_bound(monkeypatch):
    """Once searches have written to more than sipp.KEEP_BYTES of the kept arrays they are
    dropped (the next search allocates afresh) and the answers stay the same."""
    import uavfire.fleet.sipp as sipp_mod

    grid = VoxelGrid(np.zeros((3, 10, 10), np.uint8), 5.0)
    res = Reservations(grid, required_radius_m(D_MIN, grid.cell_m))
    first = sipp_plan(grid, (0, 0, 0), (9, 9, 2), UAV, res, 0, 0.0)
    assert grid in sipp_mod._BUFFERS  # a few voxels written: kept
    monkeypatch.setattr(sipp_mod, "KEEP_BYTES", 0)
    again = sipp_plan(grid, (0, 0, 0), (9, 9, 2), UAV, res, 0, 0.0)
    assert grid not in sipp_mod._BUFFERS
    third = sipp_plan(grid, (0, 0, 0), (9, 9, 2), UAV, res, 0, 0.0)
    for out in (again, third):
        assert out[:2] == first[:2] and np.array_equal(out[2].vox, first[2].vox)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bottom_up_pop_is_the_entry_heaps_pop(seed):
    """SIPP's bottom-up pop returns what the shared entry heap's pop returns and leaves the
    same heap behind, ties included (few distinct keys, so equal (f, g) pairs are common):
    the searches' order, and so their paths, do not change."""
    from uavfire.planners.heap import entry_heap_new, entry_heap_pop, entry_heap_pop_bottom_up, entry_heap_push

    rng = np.random.default_rng(seed)
    for _ in range(40):
        a, b = entry_heap_new(3000), entry_heap_new(3000)
        na = nb = 0
        pops = 0
        for _step in range(int(rng.integers(50, 2500))):
            if na == 0 or rng.random() < 0.55:
                f, g = float(rng.integers(0, 6)), float(rng.integers(0, 4))
                v = np.uint64(rng.integers(0, 1 << 40))
                na = entry_heap_push(a, na, v, f, g)
                nb = entry_heap_push(b, nb, v, f, g)
            else:
                ra, rb = entry_heap_pop(a, na), entry_heap_pop_bottom_up(b, nb)
                assert ra == rb
                na, nb = ra[3], rb[3]
                pops += 1
            assert na == nb and np.array_equal(a[: 3 * na], b[: 3 * nb])
        assert pops > 0
