"""JPS's scan bitsets against a numpy reference: the occupancy bits, and change bits that are never
clear where a voxel's cross-section differs from the previous voxel's along the axis.

A clear change bit lets a straight scan step over the voxel without reading its block, so a clear
bit over a real change would make the scan skip a forced neighbour or a wall; a set bit where
nothing changes only ends a run early. The reference reads the padded occupancy voxel by voxel
(numpy slicing, no bit tricks).
"""

from __future__ import annotations

import numpy as np
import pytest

from uavfire.planners.jps import scan_bitsets

#: bits before a bitset's first voxel (the kernel's layout, restated: the layout is what is tested)
FRONT = 64
#: the axis-major orders as transposes of a (z, y, x) array: (j, i, p), p along the axis
ORDERS = ((0, 1, 2), (0, 2, 1), (1, 2, 0))


def bits_of(row: np.ndarray, n: int) -> np.ndarray:
    """Bits ``FRONT .. FRONT + n`` of a uint64 bitset row, as bools."""
    return np.unpackbits(row.view(np.uint8), bitorder="little")[FRONT:FRONT + n].astype(bool)


def padded(occ: np.ndarray) -> np.ndarray:
    """The occupancy with a blocked border of one voxel, as the planner pads it."""
    return np.pad(occ, 1, constant_values=1)


def cross_section_changes(occ_p: np.ndarray, order) -> np.ndarray:
    """``[j, i, p]`` (axis-major): True where the 3x3 voxels around ``(j, i)`` at ``p`` differ from
    those at ``p - 1``; False on the outer lines, whose cross-section leaves the grid (no scan runs
    on them: the voxel a scan stands on is free, so not on the border)."""
    a = np.ascontiguousarray(occ_p.transpose(order)).astype(bool)
    nj, ni, n = a.shape
    out = np.zeros_like(a)
    for j in range(1, nj - 1):
        for i in range(1, ni - 1):
            block = a[j - 1:j + 2, i - 1:i + 2, :]
            out[j, i, 1:] = np.any(block[:, :, 1:] != block[:, :, :-1], axis=(0, 1))
    return out


@pytest.mark.parametrize("seed", range(12))
def test_occupancy_bits_and_change_bits_match_the_reference(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(int(s) for s in rng.integers(1, 9, 3))  # (z, y, x), 1 to 8 voxels a side
    occ = (rng.random(shape) < rng.uniform(0.0, 0.6)).astype(np.uint8)
    occ_p = padded(occ)
    bits = scan_bitsets(occ_p)
    n = occ_p.size
    assert np.array_equal(bits_of(bits[0], n), occ_p.reshape(-1).astype(bool))
    for axis, order in enumerate(ORDERS):
        want = cross_section_changes(occ_p, order).reshape(-1)
        got = bits_of(bits[1 + axis], n)
        # every real change is marked (a missed one would be wrong; an extra one only costs time)
        assert not np.any(want & ~got), f"axis {axis}: a change bit is clear where the cross-section changes"


def test_a_free_box_has_changes_only_at_its_walls():
    """Away from the grid's first and last words (all ones by design), no change bit is set in
    vain: a set bit where nothing changes would end every run there."""
    occ = np.zeros((6, 7, 40), np.uint8)
    bits = scan_bitsets(padded(occ))
    got = bits_of(bits[1], padded(occ).size).reshape(8, 9, 42)
    # along x, the line through the middle of the box changes where its 3x3 cross-section leaves
    # the padded walls (x = 1) and meets them again (x = 41); nowhere in between
    assert list(np.flatnonzero(got[4, 4])) == [1, 41]
