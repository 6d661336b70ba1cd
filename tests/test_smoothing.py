"""Smoothing (eq. 17): the basis, straight segments, clearance, vertical segments, waits, retiming."""

from __future__ import annotations

import numpy as np
import pytest

from uavfire.fleet import check_separation
from uavfire.grid import VoxelGrid
from uavfire.metrics import clearance_m, path_length_m
from uavfire.planners.astar import AStar
from uavfire.smoothing import BSPLINE_M, bspline_curve, smooth_path
from uavfire.uav import UAVSpec

UAV = UAVSpec()


def test_basis_matrix_is_eq17():
    # C(0) = (P0 + 4 P1 + P2) / 6, C(1) = (P1 + 4 P2 + P3) / 6, and the weights sum to one
    P = np.array([[0.0, 0, 0], [1, 2, 0], [3, 1, 1], [4, 4, 2]])
    pts, piece = bspline_curve(P, per_piece=4)
    np.testing.assert_allclose(pts[0], (P[0] + 4 * P[1] + P[2]) / 6)
    np.testing.assert_allclose(pts[-1], (P[1] + 4 * P[2] + P[3]) / 6)
    x = np.linspace(0, 1, 7)
    w = np.stack([np.ones_like(x), x, x**2, x**3], axis=1) @ BSPLINE_M
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    assert (w >= -1e-12).all()
    assert (piece == 0).all()


@pytest.mark.parametrize("direction", [(1, 0, 0), (1, 1, 0), (0, 1, 0), (1, -1, 0)])
def test_smoothing_a_straight_segment_changes_nothing(direction):
    grid = VoxelGrid(np.zeros((3, 20, 20), np.uint8), 5.0)
    d = np.array(direction)
    start = np.array([2, 3, 1]) if d[1] >= 0 else np.array([2, 16, 1])
    vox = np.array([start + k * d for k in range(12)])
    r = smooth_path(grid, vox, UAV, t0_s=2.0)
    grid_pts = grid.voxel_to_world(vox)
    np.testing.assert_allclose(r.points_m[0], grid_pts[0])
    np.testing.assert_allclose(r.points_m[-1], grid_pts[-1])
    # every sample on the line
    u = (grid_pts[-1] - grid_pts[0]) / np.linalg.norm(grid_pts[-1] - grid_pts[0])
    off = (r.points_m - grid_pts[0]) - ((r.points_m - grid_pts[0]) @ u)[:, None] * u
    assert np.abs(off).max() < 1e-9
    assert r.after.length_m == pytest.approx(r.before.length_m, rel=1e-12)
    assert r.after.duration_s == pytest.approx(r.before.duration_s, rel=1e-12)
    assert r.after.arrival_s == pytest.approx(r.before.arrival_s, rel=1e-12)
    assert r.after.max_pitch_deg == pytest.approx(0.0, abs=1e-9)
    assert r.after.max_yaw_deg < 1e-4  # arccos near 1: float noise of ~1e-6 deg
    assert r.n_polyline == 0 and r.n_refined == 0


def _city(seed, n=40, nz=8):
    rng = np.random.default_rng(seed)
    occ = np.zeros((nz, n, n), np.uint8)
    for _ in range(18):
        x, y = rng.integers(2, n - 6, 2)
        w, d = rng.integers(2, 6, 2)
        occ[: rng.integers(2, nz), y : y + d, x : x + w] = 1
    occ[:, :3, :3] = 0
    occ[:, -3:, -3:] = 0
    return VoxelGrid(occ, 5.0)


@pytest.mark.parametrize("seed", range(6))
def test_smoothed_path_never_enters_an_occupied_voxel(seed):
    grid = _city(seed)
    pr = AStar().plan(__import__("uavfire.problem", fromlist=["Problem"]).Problem(grid, (1, 1, 0), (38, 38, 3), UAV))
    assert pr.ok
    r = smooth_path(grid, pr.path, UAV)
    # independent: dense sampling of every segment, voxel lookup
    assert check_separation([(r.times_s, r.points_m)], 5.0, grid) == []
    q = np.concatenate([np.linspace(a, b, 60) for a, b in zip(r.points_m[:-1], r.points_m[1:])])
    v = grid.world_to_voxel(q)
    assert (grid.occ[v[:, 2], v[:, 1], v[:, 0]] == 0).all()
    # the half-cell clearance every grid path has (minus the check's sub-step)
    worst = min(clearance_m(grid, p, grid.cell_m) for p in q[::7])
    assert worst >= 0.5 * grid.cell_m - 0.1 * grid.cell_m
    # never less safe than the grid path on pitch and yaw; shorter
    assert r.after.max_pitch_deg <= max(UAV.max_pitch_deg, r.before.max_pitch_deg) + 1e-6
    assert r.after.length_m <= r.before.length_m + 1e-9
    assert r.n_key_points >= 2


def test_vertical_segments_stay_vertical_and_waits_are_kept():
    grid = VoxelGrid(np.zeros((6, 20, 20), np.uint8), 5.0)
    vox = np.array([(2, 2, 0), (2, 2, 1), (2, 2, 2), (2, 2, 3), (3, 3, 3), (4, 4, 3), (5, 4, 3), (6, 4, 3),
                    (7, 4, 3), (8, 5, 3), (9, 6, 3), (10, 6, 3), (10, 6, 2)])
    wait = np.zeros(len(vox))
    wait[0] = 3.0   # ground hold
    wait[6] = 2.5   # hover at (5, 4, 3)
    r = smooth_path(grid, vox, UAV, wait, t0_s=10.0)
    pts = grid.voxel_to_world(vox)
    # take-off column and final descent kept exactly
    np.testing.assert_allclose(r.points_m[:4], pts[:4])
    np.testing.assert_allclose(r.points_m[-1], pts[-1])
    np.testing.assert_allclose(r.points_m[-2], pts[-2])
    assert r.times_s[0] == pytest.approx(13.0)
    # the hover: a repeated point 2.5 s apart at the waypoint
    same = np.nonzero((np.abs(np.diff(r.points_m, axis=0)).sum(axis=1) == 0))[0]
    assert len(same) == 1
    np.testing.assert_allclose(r.points_m[same[0]], pts[6])
    assert r.times_s[same[0] + 1] - r.times_s[same[0]] == pytest.approx(2.5)
    assert r.after.max_pitch_deg <= UAV.max_pitch_deg
    assert np.all(np.diff(r.times_s) >= 0)
    assert r.after.length_m < r.before.length_m


def test_retiming_of_a_level_curve_is_length_over_cruise():
    grid = VoxelGrid(np.zeros((2, 20, 20), np.uint8), 5.0)
    vox = np.array([(1, 1, 1), (2, 2, 1), (3, 3, 1), (4, 3, 1), (5, 3, 1), (6, 3, 1), (7, 4, 1), (8, 5, 1)])
    r = smooth_path(grid, vox, UAV)
    assert r.after.duration_s == pytest.approx(path_length_m(r.points_m) / UAV.cruise_mps, rel=1e-9)
    assert r.after.max_yaw_deg < r.before.max_yaw_deg
