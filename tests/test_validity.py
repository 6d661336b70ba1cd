"""Validity (eq. 12-14): clearance against brute force, one "vertical" rule for every caller."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavfire import metrics, validity
from uavfire.grid import BLOCK_SHIFT, VoxelGrid
from uavfire.smoothing import _clear_kernel


def box_distance_ref(occ, cell_m, origin_m, p, blocked, outside_blocked=False, pad=0):
    """Distance from ``p`` to the nearest blocked voxel box, by listing every box (brute force).

    ``outside_blocked`` adds ``pad`` layers of blocked voxels around the grid.
    """
    nz, ny, nx = occ.shape
    lo_i = pad if outside_blocked else 0
    # every voxel of the (padded) box: blocked when outside the grid or when ``blocked`` says so
    z, y, x = np.meshgrid(np.arange(-lo_i, nz + lo_i), np.arange(-lo_i, ny + lo_i), np.arange(-lo_i, nx + lo_i),
                          indexing="ij")
    inside = (x >= 0) & (x < nx) & (y >= 0) & (y < ny) & (z >= 0) & (z < nz)
    is_blocked = ~inside
    is_blocked[inside] = [bool(blocked(v)) for v in occ[z[inside], y[inside], x[inside]]]
    if not is_blocked.any():
        return np.inf
    lo = np.asarray(origin_m) + np.stack([x[is_blocked], y[is_blocked], z[is_blocked]], axis=1) * cell_m
    gap = np.maximum(np.maximum(lo - p, p - (lo + cell_m)), 0.0)
    return float(np.sqrt((gap**2).sum(axis=1)).min())


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31), st.sampled_from([((5, 6, 7), 0.1), ((10, 13, 17), 0.004)]))
def test_clearances_match_brute_force(seed, shape_density):
    """Dense grids (every coarse block holds a building) and sparse ones (most blocks hold none,
    or only no-fly voxels, so the coarse test decides): the brute-force distances either way."""
    shape, density = shape_density
    rng = np.random.default_rng(seed)
    occ = (rng.random(shape) < density).astype(np.uint8)
    occ[rng.random(occ.shape) < 0.1] = 2  # no-fly voxels are not buildings (eq. 12)
    origin = (10.0, -20.0, 0.0)
    g = VoxelGrid(occ, cell_m=5.0, origin_m=origin)
    hi = np.asarray(origin) + np.asarray(shape[::-1]) * 5.0
    pts = rng.uniform(np.asarray(origin) - 5.0, hi + 5.0, size=(40, 3))  # some outside the grid
    got = validity.clearances_m(g, pts, 7.0)
    want = np.array([box_distance_ref(occ, 5.0, origin, p, lambda o: o == 1) for p in pts])
    want[want > 7.0] = np.inf
    assert np.allclose(got, want)
    assert validity.clearance_m(g, pts[0], 7.0) == pytest.approx(got[0])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31))
def test_box_gap_counts_every_non_free_voxel_and_the_outside(seed):
    rng = np.random.default_rng(seed)
    occ = (rng.random((3, 4, 5)) < 0.15).astype(np.uint8)
    occ[rng.random(occ.shape) < 0.1] = 2
    nz, ny, nx = occ.shape
    for q in rng.uniform(-1.5, 6.5, size=(20, 3)):
        r = 2
        got = validity.box_gap2(occ.reshape(-1), nx, ny, nz, 1.0, 0.0, 0.0, 0.0, q[0], q[1], q[2],
                                int(np.floor(q[0])) - r, int(np.floor(q[0])) + r, int(np.floor(q[1])) - r,
                                int(np.floor(q[1])) + r, int(np.floor(q[2])) - r, int(np.floor(q[2])) + r, False)
        want = box_distance_ref(occ, 1.0, (0.0, 0.0, 0.0), q, lambda o: o != 0, outside_blocked=True, pad=10)
        # boxes beyond the scanned range are at least r cells away along some axis
        if want < r:
            assert np.sqrt(got) == pytest.approx(want)
        else:
            assert np.sqrt(got) >= r - 1e-12 or np.isinf(got)


def test_smoothing_clearance_check_finds_the_first_close_segment():
    occ = np.zeros((1, 5, 9), np.uint8)
    occ[0, 2, 4] = 1
    g = VoxelGrid(occ, cell_m=1.0)
    # cell units: along y = 0.5 is clear (one cell from the building row), y = 1.6 is not
    pts = np.array([[0.5, 0.5, 0.5], [3.5, 0.5, 0.5], [3.5, 1.6, 0.5], [8.5, 1.6, 0.5]])
    assert _clear_kernel(g.occ.reshape(-1), 9, 5, 1, pts, 0.1, 0.5 - 1e-9, g.dirty_blocks, BLOCK_SHIFT) == 2
    assert _clear_kernel(g.occ.reshape(-1), 9, 5, 1, pts[:2], 0.1, 0.5 - 1e-9, g.dirty_blocks, BLOCK_SHIFT) == -1
    # the grid's faces count as blocked: a point nearer than r to the outside fails
    assert _clear_kernel(g.occ.reshape(-1), 9, 5, 1, np.array([[0.2, 0.5, 0.5]]), 0.1, 0.5 - 1e-9, g.dirty_blocks,
                         BLOCK_SHIFT) == 0


def test_one_vertical_tolerance_for_pitch_yaw_and_the_validators():
    tol = validity.VERTICAL_TOL_M
    # a climb with a horizontal drift below the tolerance is vertical for every check
    pts = np.array([[0, 0, 0], [0.4 * tol, 0, 10.0], [10, 0, 10.0], [10, 0.4 * tol, 20.0], [10, 10, 20.0]])
    assert validity.vertical_segments(pts).tolist() == [True, False, True, False]
    assert validity.max_pitch_deg(pts) == 0.0
    assert metrics.pitch_violations(pts, 30.0) == []
    assert [v.index for v in metrics.pitch_violations(pts, 30.0, vertical_ok=False)] == [0, 2]
    # the drift carries no heading: the turn is measured between +x and +y
    turn, into = validity.turns_deg(pts)
    assert turn == pytest.approx([90.0]) and into.tolist() == [3]
    assert validity.max_yaw_deg(pts) == pytest.approx(90.0)
    # a drift at the tolerance is flight: steep, and a heading of its own
    steep = pts.copy()
    steep[1, 0] = 2 * tol
    assert not validity.vertical_segments(steep)[0]
    assert validity.max_pitch_deg(steep) == pytest.approx(90.0, abs=1e-3)
    assert [v.index for v in metrics.pitch_violations(steep, 30.0)] == [0]


def test_max_angles_of_short_and_level_paths():
    assert validity.max_pitch_deg(np.zeros((1, 3))) == 0.0
    assert validity.max_yaw_deg(np.zeros((2, 3))) == 0.0
    zig = np.array([[0, 0, 0], [10, 0, 0], [10, 10, 5], [20, 10, 5]], float)
    assert validity.max_pitch_deg(zig) == pytest.approx(np.degrees(np.arctan2(5, 10)))
    assert validity.max_yaw_deg(zig) == pytest.approx(90.0)
