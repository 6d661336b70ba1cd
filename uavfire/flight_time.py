"""The eq. 8-9 flight time of each segment of a polyline: the kernel behind
:meth:`uavfire.uav.UAVSpec.segment_times_s`.

Its own module so that :mod:`uavfire.uav` (a config schema the bad-input checks build)
imports no numba.
"""

from __future__ import annotations

import math

import numpy as np

from uavfire._numba import njit


@njit
def segment_times_kernel(pts, ascent_mps, descent_mps, cruise_mps):
    """:meth:`UAVSpec.segment_times_s` in one pass (it ran ~30,000 times a seed as numpy calls
    on paths of tens of points).

    The numpy version's operations in its order: ``sqrt((dx^2 + dy^2) + dz^2)`` over the
    eq. 9 speed of :meth:`UAVSpec.segment_speeds_mps` (ascent when z rises, descent when it
    falls, else cruise); exact IEEE operations only, so the times are the same to the bit
    (tests/naive_flight.py).
    """
    n = pts.shape[0]
    out = np.empty(max(n - 1, 0))
    for k in range(n - 1):
        dx = pts[k + 1, 0] - pts[k, 0]
        dy = pts[k + 1, 1] - pts[k, 1]
        dz = pts[k + 1, 2] - pts[k, 2]
        v = ascent_mps if dz > 0 else (descent_mps if dz < 0 else cruise_mps)
        out[k] = math.sqrt(dx * dx + dy * dy + dz * dz) / v
    return out
