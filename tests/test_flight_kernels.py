"""The flown-path kernels against their numpy references (tests/naive_flight.py), to the bit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naive_flight as naive
from uavfire import mission, smoothing, validity
from uavfire.flight_time import LEVEL_TOL_M
from uavfire.uav import UAVSpec


def _lattice_path(rng, n, cell_m=5.0):
    """A walk of unit moves (26 directions, some vertical, some repeated points) at voxel centres."""
    steps = rng.integers(-1, 2, size=(n - 1, 3))
    steps[rng.random(n - 1) < 0.2, :2] = 0  # vertical climbs and descents
    steps[rng.random(n - 1) < 0.05] = 0  # hover waits: a repeated point
    vox = np.vstack([[10, 10, 3], 10 + np.cumsum(steps, axis=0) * [1, 1, 1]])
    return -123.4 + (vox + 0.5) * cell_m


def _paths():
    rng = np.random.default_rng(7)
    out = [np.zeros((0, 3)), np.zeros((1, 3)), np.zeros((2, 3)), np.array([[0, 0, 0], [0, 0, 5.0], [0, 0, 10.0]]),
           np.array([[0, 0, 0], [5, 0, 0], [5, 5, 0], [0, 5, 0.0]]),  # two 90 deg turns, exactly
           np.array([[0, 0, 0], [5, 0, 0], [0, 0, 0.0]]),  # a reversal: 180 deg
           np.array([[0, 0, 0], [5, 0, 0], [5, 0, 5], [10, 0, 5.0]])]  # a vertical between headings
    for n in (3, 5, 17, 60, 300):
        out.append(_lattice_path(rng, n))
        out.append(rng.normal(0, 50, size=(n, 3)))
        out.append(np.cumsum(rng.normal(0, 1e-6, size=(n, 3)), axis=0))  # runs near the vertical tolerance
    return out


PATHS = _paths()
UAV = UAVSpec()


@pytest.mark.parametrize("k", range(len(PATHS)))
def test_segment_times_match_numpy_bitwise(k):
    p = PATHS[k]
    ref = naive.segment_times_s(p, UAV.cruise_mps, UAV.ascent_mps, UAV.descent_mps)
    got = UAV.segment_times_s(p)
    assert got.dtype == np.float64 and np.array_equal(got, ref)
    assert np.array_equal(UAV.segment_times_s(p[::-1]), naive.segment_times_s(p[::-1], 23.0, 6.0, 5.0))


@pytest.mark.parametrize("k", range(len(PATHS)))
def test_turns_and_max_angles_match_numpy_bitwise(k):
    p = PATHS[k]
    ref_y, ref_into = naive.turns_deg(p)
    got_y, got_into = validity.turns_deg(p)
    assert np.array_equal(got_y, ref_y) and np.array_equal(got_into, ref_into)
    assert got_into.dtype == np.int64
    assert validity.max_yaw_deg(p) == (float(ref_y.max()) if ref_y.size else 0.0)
    assert validity.max_pitch_deg(p) == naive.max_pitch_deg(p)


@pytest.mark.parametrize("k", range(len(PATHS)))
@pytest.mark.parametrize("step_m", [0.5, 3.0, 1e9])
def test_densify_matches_numpy_bitwise(k, step_m):
    p = PATHS[k]
    assert np.array_equal(mission.densify_m(p, step_m), naive.densify_m(p, step_m))


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 40), st.integers(0, 2**31), st.floats(1e-3, 100.0))
def test_flight_kernels_on_random_polylines(n, seed, scale):
    rng = np.random.default_rng(seed)
    p = rng.normal(0, scale, size=(n, 3))
    p[rng.random(n) < 0.3, :2] = p[0, :2]  # some vertical segments
    assert np.array_equal(UAV.segment_times_s(p), naive.segment_times_s(p, 23.0, 6.0, 5.0))
    assert all(np.array_equal(a, b) for a, b in zip(validity.turns_deg(p), naive.turns_deg(p)))
    assert validity.max_pitch_deg(p) == naive.max_pitch_deg(p)
    assert np.array_equal(mission.densify_m(p, scale / 3), naive.densify_m(p, scale / 3))
    assert np.array_equal(UAV.segment_times_s(p), naive.curve_segment_times_s(p, 23.0, 6.0, 5.0))


def test_piece_index_matches_the_spline_layout():
    rng = np.random.default_rng(3)
    for n_ctrl in (4, 5, 9):
        for per_piece in (1, 4, 16):
            pts, piece = smoothing.bspline_curve(rng.normal(size=(n_ctrl, 3)), per_piece)
            # piece 0: its per_piece + 1 points; each later piece: per_piece more
            want = np.concatenate([np.zeros(per_piece + 1, np.int64), np.repeat(np.arange(1, n_ctrl - 3), per_piece)])
            assert np.array_equal(piece, want) and len(pts) == len(want)


@pytest.mark.parametrize("k", range(len(PATHS)))
@pytest.mark.parametrize("spacing_m", [0.3, 1.0, 7.0, 1e9])
def test_resample_matches_numpy_interp_bitwise(k, spacing_m):
    p = PATHS[k]
    if len(p) == 0:
        return
    got, got_i = smoothing._resample(p, spacing_m)
    ref, ref_i = naive.resample(p, spacing_m)
    assert np.array_equal(got, ref) and np.array_equal(got_i, ref_i)


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 60), st.integers(0, 2**31), st.floats(0.05, 20.0), st.booleans())
def test_resample_on_random_and_spline_polylines(n, seed, spacing_m, spline):
    rng = np.random.default_rng(seed)
    p = np.cumsum(rng.normal(0, 3, size=(n, 3)), axis=0)
    p[rng.random(n) < 0.2] = p[0]  # repeated points and returns to the start
    if spline and n >= 4:
        p = smoothing.bspline_curve(p)[0]
    got, got_i = smoothing._resample(p, spacing_m)
    ref, ref_i = naive.resample(p, spacing_m)
    assert np.array_equal(got, ref) and np.array_equal(got_i, ref_i)


@pytest.mark.parametrize("k", range(len(PATHS)))
def test_curve_times_and_cell_units_match_numpy_bitwise(k):
    p = PATHS[k]
    got = UAV.segment_times_s(p)  # what smoothing retimes its curves with
    ref = naive.curve_segment_times_s(p, UAV.cruise_mps, UAV.ascent_mps, UAV.descent_mps, LEVEL_TOL_M)
    assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref))
    origin = np.array([-123.4, 5.25, 0.0])
    assert np.array_equal(smoothing._cell_units(np.ascontiguousarray(p), origin, 5.0), (p - origin) / 5.0)
