"""Per-run peak memory (uavfire.resources): the peak is this run's, not the worker's lifetime."""

import os
import subprocess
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


_HUGE_PAGE_PROBE = """
import re, sys
if sys.argv[1] == "numpy-first":
    import numpy
import uavfire
import numpy as np
def rss_mb():
    return int(re.search(r"VmRSS:\\s+(\\d+)", open("/proc/self/status").read()).group(1)) / 1024
a = np.empty(50_000_000)  # 400 MB, not touched
before = rss_mb()
a[::500_000] = 1.0  # 100 touches, 4 MB apart: 100 pages of 4 KB, or 100 huge pages of 2 MB
print(np._core.multiarray._get_madvise_hugepage(), rss_mb() - before)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="transparent huge pages are Linux's")
@pytest.mark.parametrize("order", ["uavfire-first", "numpy-first"])
def test_sparse_touches_of_a_big_array_map_small_pages(order):
    """After ``import uavfire`` numpy no longer asks for huge pages, whichever was imported
    first: 100 scattered touches of a 400 MB array map about 0.4 MB, not 200 MB (on a
    machine whose THP mode is ``madvise``; with ``never`` both ways map small pages)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
    out = subprocess.run([sys.executable, "-c", _HUGE_PAGE_PROBE, order], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0] == "False"
    assert float(out[1]) < 20.0


def test_a_users_huge_page_choice_is_kept():
    env = {**os.environ, "NUMPY_MADVISE_HUGEPAGE": "1"}
    out = subprocess.run([sys.executable, "-c", "import uavfire, numpy as np; "
                          "print(np._core.multiarray._get_madvise_hugepage())"], env=env, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out == "True"
