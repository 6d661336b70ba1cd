"""Slow, obvious references of the flown-path quantities: eq. 8-9 segment times (the speed envelope), turns
(eq. 14) and the densified polyline of the clearance check.

They are the numpy forms the kernels replaced (``uavfire.flight_time.segment_times_kernel``,
``uavfire.validity._turn_cos_kernel``, ``uavfire.mission._densify_kernel``), written out
from the documentation again; nothing here imports uavfire. The kernels must agree with
them to the bit (tests/test_flight_kernels.py): their values feed rows and limit checks.
"""

from __future__ import annotations

import numpy as np

#: a segment whose horizontal run is below this (metres) is vertical (docs/model.md)
VERTICAL_TOL_M = 1e-6


def segment_times_s(points_m, cruise_mps, ascent_mps, descent_mps) -> np.ndarray:
    """Eq. 8-9 as a speed envelope: each segment's horizontal run at cruise against its climb
    at the ascent rate or its drop at the descent rate, whichever takes longer (a height
    change below 1e-6 m is level); the same as :func:`curve_segment_times_s`."""
    return curve_segment_times_s(points_m, cruise_mps, ascent_mps, descent_mps)


def turn_cosines(points_m) -> tuple[np.ndarray, np.ndarray]:
    """Cosines (clipped) between the unit headings of consecutive non-vertical segments, and
    the segment each turn leads into."""
    d = np.diff(np.asarray(points_m, np.float64).reshape(-1, 3), axis=0)[:, :2]
    n = np.hypot(d[:, 0], d[:, 1])
    moving = np.flatnonzero(n >= VERTICAL_TOL_M)
    if len(moving) < 2:
        return np.zeros(0), np.zeros(0, np.int64)
    h = d[moving] / n[moving, None]
    return np.clip((h[1:] * h[:-1]).sum(axis=1), -1.0, 1.0), moving[1:]


def turns_deg(points_m) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 14: the turning angles (degrees) and the segment each leads into."""
    cos, into = turn_cosines(points_m)
    return np.degrees(np.arccos(cos)), into


def max_pitch_deg(points_m) -> float:
    """Eq. 13: the largest |pitch| of a non-vertical segment, else 0."""
    d = np.diff(np.asarray(points_m, np.float64).reshape(-1, 3), axis=0)
    if len(d) == 0:
        return 0.0
    horiz = np.hypot(d[:, 0], d[:, 1])
    keep = ~(horiz < VERTICAL_TOL_M)
    pitch = np.abs(np.degrees(np.arctan2(d[:, 2], horiz)))
    return float(pitch[keep].max()) if keep.any() else 0.0


def densify_m(points_m, step_m) -> np.ndarray:
    """The polyline with ``max(ceil(L / step_m), 1)`` evenly spaced points per piece of length L
    (its end included), after the first point."""
    p = np.asarray(points_m, np.float64).reshape(-1, 3)
    if len(p) < 2:
        return p.copy()
    out = [p[0]]
    for i in range(len(p) - 1):
        d = p[i + 1] - p[i]
        k = max(int(np.ceil(np.sqrt(((d**2).sum())) / step_m)), 1)
        for j in range(1, k + 1):
            out.append(p[i] + (j / k) * d)
    return np.array(out)


def resample(dense, spacing_m) -> tuple[np.ndarray, np.ndarray]:
    """Points at a fixed arc-length spacing along a polyline, and the index of the input point
    before each: repeated points (closer than 1e-12) dropped, ``m = ceil(total / spacing_m)``
    samples ``i * total / m`` and ``total`` itself, interpolated linearly on the arc length
    (np.interp), the ends exactly the polyline's."""
    dense = np.asarray(dense, np.float64).reshape(-1, 3)
    seg = [float(np.sqrt(((dense[i] - dense[i - 1]) ** 2).sum())) for i in range(1, len(dense))]
    idx_map = np.array([0] + [i for i in range(1, len(dense)) if seg[i - 1] > 1e-12], np.int64)
    d = dense[idx_map]
    arc = [0.0]
    for i in range(1, len(d)):
        arc.append(arc[-1] + float(np.sqrt(((d[i] - d[i - 1]) ** 2).sum())))
    arc = np.array(arc)
    total = arc[-1]
    if total <= 0:
        return d[:1].copy(), idx_map[:1]
    m = max(1, int(np.ceil(total / spacing_m - 1e-9)))
    step = total / m
    s = np.array([i * step for i in range(m)] + [total])
    out = np.stack([np.interp(s, arc, d[:, k]) for k in range(3)], axis=1)
    out[0], out[m] = d[0], d[-1]
    j = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(d) - 1)
    return out, idx_map[j]


def curve_segment_times_s(points_m, cruise_mps, ascent_mps, descent_mps, level_tol_m=1e-6) -> np.ndarray:
    """The continuous eq. 9 of a smoothed curve: ``max(horizontal / cruise, climb / ascent,
    drop / descent)`` per segment, a height change below ``level_tol_m`` counting as level."""
    d = np.diff(np.asarray(points_m, np.float64).reshape(-1, 3), axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    dz = np.where(np.abs(d[:, 2]) < level_tol_m, 0.0, d[:, 2])
    vert = np.where(dz > 0, dz / ascent_mps, -dz / descent_mps)
    return np.maximum(horiz / cruise_mps, vert)
