"""Thinning a flown trajectory into waypoints: Douglas-Peucker in 3D (docs/export.md "Waypoints").

The smoothed trajectory is sampled every ``fleet.smooth_spacing_m``; a ground
station wants a few waypoints joined by straight legs. Douglas-Peucker keeps the
fewest points such that every dropped point lies within ``tolerance_m`` of the
straight leg that replaces it (3D distance, so climbs keep their shape too).
Points that must stay are kept whatever the tolerance: the ends and every
hover-wait point (a repeated position).
"""

from __future__ import annotations

import numpy as np

#: the default thinning tolerance, metres (docs/export.md)
TOLERANCE_M = 1.0


def point_segment_distance_m(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each point ``p`` (n, 3) to the segment ``a``-``b``."""
    ab = b - a
    L2 = float(ab @ ab)
    if L2 == 0.0:
        return np.linalg.norm(p - a, axis=1)
    t = np.clip((p - a) @ ab / L2, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def douglas_peucker(points_m, tolerance_m: float = TOLERANCE_M, keep=None) -> np.ndarray:
    """Indices of the points Douglas-Peucker keeps, ascending.

    Parameters
    ----------
    points_m : array (n, 3)
    tolerance_m : float
        Largest distance of a dropped point from the kept polyline, > 0.
    keep : array of bool (n,), optional
        Points that are always kept (they split the path into parts thinned apart).

    Notes
    -----
    Iterative (an explicit stack), so a long trajectory never hits the recursion limit.
    """
    p = np.asarray(points_m, dtype=np.float64)
    n = len(p)
    if not (np.isfinite(tolerance_m) and tolerance_m > 0):
        raise ValueError(f"tolerance_m={tolerance_m!r} is not allowed; must be > 0")
    if n <= 2:
        return np.arange(n)
    kept = np.zeros(n, dtype=bool)
    kept[[0, n - 1]] = True
    if keep is not None:
        kept |= np.asarray(keep, dtype=bool)
    anchors = np.flatnonzero(kept)
    stack = list(zip(anchors[:-1], anchors[1:]))
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        d = point_segment_distance_m(p[i + 1 : j], p[i], p[j])
        k = int(np.argmax(d))
        if d[k] > tolerance_m:
            m = i + 1 + k
            kept[m] = True
            stack += [(i, m), (m, j)]
    return np.flatnonzero(kept)
