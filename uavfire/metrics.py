"""Objectives (eq. 6-10) and constraint validators (eq. 11-14).

Validators return the violations they find as :class:`Violation` records rather
than raising: a mission records them per row (docs/model.md "UAV and objectives").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavfire.grid import FREE, VoxelGrid, move_allowed
from uavfire.uav import UAVSpec
from uavfire.validity import clearances_m, pitch_profile, yaw_deg


@dataclass(frozen=True)
class Violation:
    """One broken constraint.

    ``kind`` is one of ``altitude``, ``clearance``, ``pitch``, ``yaw``, ``move``,
    ``occupied``; ``index`` the waypoint or segment; ``value`` and ``limit`` in the
    constraint's unit (metres or degrees).
    """

    kind: str
    index: int
    value: float
    limit: float


def _pts(points_m) -> np.ndarray:
    return np.asarray(points_m, dtype=np.float64).reshape(-1, 3)


def path_length_m(points_m) -> float:
    """Length of a polyline (eq. 6)."""
    p = _pts(points_m)
    if len(p) < 2:
        return 0.0
    return float(np.sqrt((np.diff(p, axis=0) ** 2).sum(axis=1)).sum())


def flight_time_s(points_m, uav: UAVSpec, delay_s: float = 0.0) -> float:
    """Flight time of one UAV (eq. 8): segment lengths over eq. 9 speeds, plus delays."""
    return float(uav.segment_times_s(points_m).sum() + delay_s)


def last_arrival_s(arrivals_s) -> float:
    """C2: the arrival time of the last UAV (eq. 10)."""
    a = np.asarray(list(arrivals_s), dtype=np.float64)
    return float(a.max()) if a.size else float("nan")


# -- validators ---------------------------------------------------------------


def altitude_violations(points_m, h_min_m: float, h_max_m: float, skip_ends: int = 0) -> list[Violation]:
    """Waypoints outside ``H_min <= z <= H_max`` (eq. 11).

    ``skip_ends`` waypoints at each end are exempt: take-off and the final approach
    may leave the band (docs/model.md "Altitude band, base and take-off").
    """
    p = _pts(points_m)
    z = p[skip_ends : max(len(p) - skip_ends, skip_ends), 2]
    low = z < h_min_m - 1e-9
    bad = np.flatnonzero(low | (z > h_max_m + 1e-9))
    return [Violation("altitude", int(i) + skip_ends, float(z[i]), float(h_min_m if low[i] else h_max_m)) for i in bad]


def clearance_violations(grid: VoxelGrid, points_m, d_min_m: float) -> list[Violation]:
    """Waypoints closer than ``D_min`` to a building (eq. 12; :func:`uavfire.validity.clearances_m`)."""
    c = clearances_m(grid, points_m, d_min_m)
    return [Violation("clearance", int(i), float(c[i]), float(d_min_m)) for i in np.flatnonzero(c < d_min_m - 1e-9)]


def pitch_violations(points_m, max_pitch_deg: float, vertical_ok: bool = True, profile=None) -> list[Violation]:
    """Segments steeper than ``theta_max`` (eq. 13).

    With ``vertical_ok`` a vertical segment (:func:`uavfire.validity.vertical_segments`)
    is allowed: rotorcraft climb and descend vertically, and eq. 13 is undefined
    there (zero horizontal run). ``profile``: :func:`uavfire.validity.pitch_profile` of
    the points, when the caller has it already.
    """
    vertical, ang = pitch_profile(points_m) if profile is None else profile
    bad = ang > max_pitch_deg + 1e-9
    if vertical_ok:
        bad &= ~vertical
    return [Violation("pitch", int(i), float(ang[i]), float(max_pitch_deg)) for i in np.flatnonzero(bad)]


def yaw_violations(points_m, max_yaw_deg: float, yaw=None) -> list[Violation]:
    """Turns sharper than ``omega_max`` (eq. 14). ``yaw``: :func:`uavfire.validity.yaw_deg` of
    the points, when the caller has it already."""
    y = yaw_deg(points_m) if yaw is None else yaw
    return [Violation("yaw", int(i), float(y[i]), float(max_yaw_deg)) for i in np.flatnonzero(y > max_yaw_deg + 1e-9)]


def path_violations(grid: VoxelGrid, path) -> list[Violation]:
    """Grid-path validity: every waypoint free, every step a legal unit move.

    A legal move needs every voxel of the box it spans free (no corner cutting).
    """
    v = np.asarray(path, dtype=np.int64).reshape(-1, 3)
    out = []
    for i, w in enumerate(v):
        if not grid.in_bounds(w) or grid.occ[w[2], w[1], w[0]] != FREE:
            out.append(Violation("occupied", i, 1.0, 0.0))
    for i in range(len(v) - 1):
        if not move_allowed(grid.occ, v[i], v[i + 1] - v[i]):
            out.append(Violation("move", i, 1.0, 0.0))
    return out
