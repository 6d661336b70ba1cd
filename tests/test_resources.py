"""Per-run peak memory (uavfire.resources): the peak is this run's, not the worker's lifetime."""

import sys

import numpy as np
import pytest

from uavfire.resources import peak_rss_mb, reset_peak_rss


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the per-run reset is Linux's /proc/self/clear_refs")
def test_the_peak_is_reset_between_runs():
    assert reset_peak_rss()
    before = peak_rss_mb()
    big = np.ones(256 * 2**20 // 8)  # 256 MiB, every page touched
    big_peak = peak_rss_mb()
    assert big_peak >= before + 200
    del big
    assert reset_peak_rss()
    assert peak_rss_mb() < big_peak - 200  # a later run is not charged with the earlier one


def test_a_search_touches_only_the_pages_it_reaches():
    """The search buffers are allocated, not filled: a short query on a 100 M-voxel grid
    adds far less than the 13 bytes per voxel the buffers span (issue 12: <= 1 GB per job)."""
    from uavfire.grid import VoxelGrid
    from uavfire.planners.astar import AStar
    from uavfire.problem import Problem

    grid = VoxelGrid(np.zeros((40, 1600, 1600), np.uint8), cell_m=5.0)  # 102 M voxels, 102 MB
    grid.padded  # the padded occupancy is part of the grid, not of the search
    reset_peak_rss()
    before = peak_rss_mb()
    r = AStar().plan(Problem(grid, (10, 10, 5), (60, 40, 8)))
    assert r.ok
    spanned_mb = 13 * grid.occ.size / 2**20
    assert peak_rss_mb() - before < 0.25 * spanned_mb


def test_hold_and_release_gc():
    """The cold start's collector hold (uavfire.bench as a command): release restarts only what hold stopped."""
    import gc

    from uavfire import resources

    assert gc.isenabled()
    resources.release_gc()  # nothing held: a no-op
    assert gc.isenabled()
    try:
        resources.hold_gc()
        assert not gc.isenabled()
        resources.release_gc()
        assert gc.isenabled() and gc.get_freeze_count() > 0
        resources.release_gc()
        assert gc.isenabled()
    finally:
        gc.unfreeze()
        gc.enable()
