"""Grid conventions, the move rule, UAV timing (eq. 8-9) and the validators (eq. 6-14)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import legal_moves
from uavfire import metrics, validity
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, VoxelGrid, block_bit, move_allowed
from uavfire.uav import UAVSpec


def test_moves_and_step_lengths():
    assert MOVES.shape == (26, 3) and len({tuple(m) for m in MOVES}) == 26
    assert sorted(set(np.round(MOVE_CELLS, 9))) == pytest.approx([1.0, math.sqrt(2), math.sqrt(3)])
    assert (np.bincount(np.abs(MOVES).sum(axis=1)) == [0, 6, 12, 8]).all()
    # a 3-axis diagonal needs all 7 other voxels of its 2x2x2 box
    m = int(np.flatnonzero((MOVES == (1, 1, 1)).all(axis=1))[0])
    assert bin(int(MOVE_REQUIRED[m])).count("1") == 7
    assert MOVE_REQUIRED[m] & block_bit(1, 0, 0) and not MOVE_REQUIRED[m] & block_bit(-1, 0, 0)


def test_padded_view_offsets_and_border():
    occ = np.zeros((2, 3, 4), np.uint8)
    g = VoxelGrid(occ, cell_m=5.0)
    pg = g.padded
    assert (pg.pz, pg.py, pg.px) == (4, 5, 6)
    full = pg.occ.reshape(4, 5, 6)
    assert (full[1:-1, 1:-1, 1:-1] == 0).all() and full[0].all() and full[:, :, 0].all()
    for v in [(0, 0, 0), (3, 2, 1), (1, 1, 0)]:
        i = pg.index(v)
        assert tuple(pg.unravel([i])[0]) == v
        for m, d in enumerate(MOVES):
            assert tuple(pg.unravel([i + pg.offsets[m]])[0]) == tuple(np.add(v, d))
    assert (pg.offsets_u.view(np.int64) == pg.offsets).all()


def test_world_voxel_round_trip():
    g = VoxelGrid(np.zeros((3, 4, 5), np.uint8), cell_m=5.0, origin_m=(100.0, -50.0, 0.0))
    v = np.array([[0, 0, 0], [4, 3, 2]])
    w = g.voxel_to_world(v)
    assert w[0] == pytest.approx([102.5, -47.5, 2.5])
    assert (g.world_to_voxel(w) == v).all()
    assert tuple(g.world_to_voxel([100.0, -50.0, 0.0])) == (0, 0, 0)


@pytest.mark.parametrize("occ, cell, needle", [
    (np.zeros((2, 2)), 5.0, "3 dimensions"), (np.zeros((0, 2, 2)), 5.0, "non-empty"),
    (np.zeros((1, 2, 2)), 0.0, "cell_m"), (np.full((1, 2, 2), 3), 5.0, "occ values"),
])
def test_bad_grids(occ, cell, needle):
    with pytest.raises(ValueError, match=needle):
        VoxelGrid(occ, cell_m=cell)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31))
def test_move_allowed_matches_the_reference_rule(seed):
    rng = np.random.default_rng(seed)
    occ = (rng.random((3, 3, 3)) < 0.3).astype(np.uint8)
    occ[1, 1, 1] = 0
    want = {t for t, _ in legal_moves(occ, (1, 1, 1))}
    got = {tuple(np.add((1, 1, 1), d)) for d in MOVES if move_allowed(occ, (1, 1, 1), d)}
    assert got == want
    # and the kernel's bit masks encode the same rule
    blocked = sum(block_bit(dx, dy, dz) for dx, dy, dz in itertools.product((-1, 0, 1), repeat=3)
                  if occ[1 + dz, 1 + dy, 1 + dx])
    masks = {tuple(np.add((1, 1, 1), d)) for m, d in enumerate(MOVES) if not blocked & MOVE_REQUIRED[m]}
    assert masks == want


def test_eq9_speeds_and_eq8_times():
    uav = UAVSpec()
    pts = np.array([[0, 0, 0], [0, 0, 12.0], [23.0, 0, 12.0], [23.0, 0, 2.0], [26.0, 4.0, 2.0]])
    # level and vertical segments: eq. 9 as printed (ascent, cruise, descent, cruise)
    assert uav.segment_times_s(pts) == pytest.approx([2.0, 1.0, 2.0, 5 / 23])
    assert metrics.flight_time_s(pts, uav, delay_s=3.0) == pytest.approx(5.0 + 5 / 23 + 3.0)
    # a slanted segment flies within the envelope: the slower of its horizontal part at cruise
    # and its height change at the climb (descent) rate, not its whole length at 6 (5) m/s
    assert uav.segment_times_s([[0, 0, 0], [3.0, 0, 4.0]]) == pytest.approx([4.0 / 6.0])
    assert uav.segment_times_s([[0, 0, 0], [191.0, 0, -15.0]]) == pytest.approx([191.0 / 23.0])
    assert uav.segment_times_s([[0, 0, 50.0], [10.0, 0, 40.0]]) == pytest.approx([10.0 / 5.0])
    # the same rule for a displacement on its own, in metres or in cells
    assert uav.move_times_s([[3.0, 0, 4.0], [2.0, 1.0, 0.0]]) == pytest.approx([4.0 / 6.0, 5**0.5 / 23.0])
    assert uav.waypoint_times_s(pts, t0_s=10.0)[-1] == pytest.approx(15.0 + 5 / 23)
    with pytest.raises(ValueError, match="uav.ascent_mps"):
        UAVSpec(ascent_mps=0)


def test_eq6_length_and_c2_last_arrival():
    a = [[0, 0, 0], [3, 4, 0]]
    b = [[0, 0, 0], [0, 0, 2], [1, 0, 2]]
    assert metrics.path_length_m(a) == 5.0
    assert metrics.last_arrival_s([3.0, 7.5, 1.0]) == 7.5


def test_altitude_and_clearance_validators():
    pts = [[0, 0, 5.0], [0, 0, 40.0], [0, 0, 130.0], [0, 0, 60.0]]
    v = metrics.altitude_violations(pts, 30.0, 120.0)
    assert [(x.index, x.value, x.limit) for x in v] == [(0, 5.0, 30.0), (2, 130.0, 120.0)]
    assert [x.index for x in metrics.altitude_violations(pts, 30.0, 120.0, skip_ends=1)] == [2]
    occ = np.zeros((4, 4, 4), np.uint8)
    occ[0, 0, 0] = 1  # a building voxel spanning [0, 5]^3
    g = VoxelGrid(occ, cell_m=5.0)
    assert validity.clearance_m(g, [7.5, 2.5, 2.5], 20.0) == pytest.approx(2.5)
    assert validity.clearance_m(g, [12.5, 12.5, 12.5], 5.0) == math.inf
    viol = metrics.clearance_violations(g, [[7.5, 2.5, 2.5], [17.5, 2.5, 2.5]], 5.0)
    assert [(x.index, round(x.value, 6)) for x in viol] == [(0, 2.5)]


def test_pitch_and_yaw_validators():
    pts = [[0, 0, 0], [0, 0, 10], [10, 0, 10], [20, 0, 20], [20, 10, 20], [30, 10, 20]]
    p = validity.pitch_deg(pts)
    assert p == pytest.approx([90, 0, 45, 0, 0])
    assert [v.index for v in metrics.pitch_violations(pts, 30.0)] == [2]  # vertical climb exempt
    assert [v.index for v in metrics.pitch_violations(pts, 30.0, vertical_ok=False)] == [0, 2]
    # headings: +x, +x, +y, +x (the vertical first segment has none)
    assert validity.yaw_deg(pts) == pytest.approx([0, 90, 90])
    assert metrics.yaw_violations(pts, 90.0) == []
    assert [v.index for v in metrics.yaw_violations(pts, 45.0)] == [1, 2]


def test_path_validator_flags_corner_cuts_and_occupied_voxels():
    occ = np.zeros((1, 2, 2), np.uint8)
    occ[0, 0, 1] = 1
    g = VoxelGrid(occ, 1.0)
    assert metrics.path_violations(g, [(0, 0, 0), (0, 1, 0), (1, 1, 0)]) == []
    kinds = [(v.kind, v.index) for v in metrics.path_violations(g, [(0, 0, 0), (1, 1, 0)])]
    assert kinds == [("move", 0)]
    kinds = [(v.kind, v.index) for v in metrics.path_violations(g, [(0, 0, 0), (1, 0, 0)])]
    assert kinds == [("occupied", 1), ("move", 0)]
    assert [v.kind for v in metrics.path_violations(g, [(0, 0, 0), (0, 0, 0)])] == ["move"]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31), st.sampled_from([0.0, 2.0, 5.0, 7.5, 10.0, 12.0]))
def test_inflate_matches_brute_force_clearance(seed, clearance_m):
    from reference import inflate_reference
    from uavfire.grid import inflate

    rng = np.random.default_rng(seed)
    occ = (rng.random((4, 6, 7)) < 0.08).astype(np.uint8)
    occ[rng.random(occ.shape) < 0.05] = 2
    got = inflate(VoxelGrid(occ, cell_m=5.0), clearance_m).occ
    assert (got == inflate_reference(occ, 5.0, clearance_m)).all()
    # and every point of every free voxel left (its centre and its 8 corners) satisfies
    # eq. 12 by the validator's own measure, so a segment through free voxels does too
    g = VoxelGrid(got, cell_m=5.0)
    free = np.argwhere(got == 0)[:, ::-1]
    corners = np.array([(i, j, k) for i in (-0.5, 0.5) for j in (-0.5, 0.5) for k in (-0.5, 0.5)])
    pts = (free[:, None, :] + 0.5 + np.vstack([[0, 0, 0], corners])[None]).reshape(-1, 3) * 5.0
    raw = VoxelGrid(occ, cell_m=5.0)
    assert not metrics.clearance_violations(raw, pts, clearance_m - 1e-6)


def test_inflate_keeps_listed_voxels_and_rejects_bad_radius():
    from uavfire.grid import inflate

    occ = np.zeros((3, 3, 3), np.uint8)
    occ[0, 1, 1] = 1
    g = inflate(VoxelGrid(occ, cell_m=5.0), 5.0, keep=[(1, 1, 1)])
    assert g.occ[1, 1, 1] == 0 and g.occ[1, 1, 0] == 2 and g.occ[0, 1, 1] == 1
    with pytest.raises(ValueError, match="clearance_m"):
        inflate(VoxelGrid(occ, cell_m=5.0), -1.0)
