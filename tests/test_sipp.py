"""SIPP: optimal without reservations (vs naive_fleet.min_flight_time_s, heapq Dijkstra over eq. 9 move times), waits
when a window is reserved, conflict-free, statuses."""

from __future__ import annotations

import numpy as np
import pytest

from naive_fleet import NaiveReservations, min_flight_time_s, naive_first_conflict, naive_min_separation
from reference import path_is_legal
from uavfire.fleet import Reservations, TimedPath, check_separation, required_radius_m, sipp_plan
from uavfire.grid import VoxelGrid
from uavfire.planners.common import KernelCode
from uavfire.uav import UAVSpec

UAV = UAVSpec()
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
