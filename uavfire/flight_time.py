"""Flight time of each segment of a polyline (eq. 8-9 as a speed envelope): the kernel behind
:meth:`uavfire.uav.UAVSpec.segment_times_s`, shared by grid paths, RRT*'s and APF's chords,
smoothed curves, SIPP's moves and improved A*'s time term.

Its own module so that :mod:`uavfire.uav` (a config schema the bad-input checks build)
imports no numba.
"""

from __future__ import annotations

import math

import numpy as np

from uavfire._numba import njit

#: a height change below this (metres) counts as level: a smoothed curve's float noise must not
#: make a level stretch a climb (grid points differ by whole cells or not at all)
LEVEL_TOL_M = 1e-6


@njit(inline="always")
def envelope_time_s(dx, dy, dz, cruise_mps, ascent_mps, descent_mps, level_tol_m):
    """The time of one segment ``(dx, dy, dz)`` (m) by the speed envelope of eq. 8-9: the rule
    itself, which :func:`envelope_times_kernel` and the deconfliction's arrival kernel apply."""
    h = math.hypot(dx, dy) / cruise_mps
    if abs(dz) < level_tol_m:
        dz = 0.0
    v = dz / ascent_mps if dz > 0 else -dz / descent_mps
    return h if (h > v or np.isnan(h)) else v  # a tie gives v: np.maximum(0.0, -0.0) is -0.0


@njit
def envelope_times_kernel(pts, cruise_mps, ascent_mps, descent_mps, level_tol_m):
    """Time of each segment of ``pts`` (n, 3), float64[n - 1]: the horizontal speed at most
    ``cruise_mps`` and the vertical speed at most ``ascent_mps`` / ``descent_mps``,
    ``t = max(hypot(dx, dy) / cruise, dz / ascent if dz > 0 else -dz / descent)``
    (eq. 8-9 read as a speed envelope; docs/model.md, "UAV and objectives"). On level and
    vertical segments this is eq. 9 as printed.

    ``dz`` below ``level_tol_m`` is zeroed; libm's hypot (as np.hypot); the larger as
    ``np.maximum`` picks it (nan wins; on a tie the second, as numpy's SIMD loop does), so
    the numpy form in tests/naive_flight.py gives the same bits.
    """
    n = pts.shape[0]
    out = np.empty(max(n - 1, 0))
    for k in range(n - 1):
        out[k] = envelope_time_s(pts[k + 1, 0] - pts[k, 0], pts[k + 1, 1] - pts[k, 1], pts[k + 1, 2] - pts[k, 2],
                                 cruise_mps, ascent_mps, descent_mps, level_tol_m)
    return out


@njit
def segment_times_kernel(pts, cruise_mps, ascent_mps, descent_mps):
    """:func:`envelope_times_kernel` at :data:`LEVEL_TOL_M` (:meth:`UAVSpec.segment_times_s`)."""
    return envelope_times_kernel(pts, cruise_mps, ascent_mps, descent_mps, LEVEL_TOL_M)
