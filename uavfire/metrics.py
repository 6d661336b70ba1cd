"""Objectives (eq. 6-10) and constraint validators (eq. 11-14).

Validators return the violations they find as :class:`Violation` records rather
than raising: a mission records them per row (DESIGN.md "UAV").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavfire._numba import njit
from uavfire.grid import BUILDING, FREE, VoxelGrid, move_allowed
from uavfire.uav import UAVSpec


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


def total_length_m(paths_m) -> float:
    """C1: the summed path length of all UAVs (eq. 7)."""
    return float(sum(path_length_m(p) for p in paths_m))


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
    may leave the band (DESIGN.md "Grid").
    """
    p = _pts(points_m)
    out = []
    for i in range(skip_ends, len(p) - skip_ends):
        z = p[i, 2]
        if z < h_min_m - 1e-9:
            out.append(Violation("altitude", i, float(z), float(h_min_m)))
        elif z > h_max_m + 1e-9:
            out.append(Violation("altitude", i, float(z), float(h_max_m)))
    return out


def clearance_m(grid: VoxelGrid, point_m, search_m: float) -> float:
    """Distance from a world point to the nearest building voxel (its box, not its centre).

    Returns ``inf`` when no building lies within ``search_m``.
    """
    p = np.asarray(point_m, dtype=np.float64)
    lo = grid.world_to_voxel(p - search_m)
    hi = grid.world_to_voxel(p + search_m)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, np.array([grid.nx, grid.ny, grid.nz]) - 1)
    if np.any(hi < lo):
        return float("inf")
    sub = grid.occ[lo[2] : hi[2] + 1, lo[1] : hi[1] + 1, lo[0] : hi[0] + 1]
    zz, yy, xx = np.nonzero(sub == BUILDING)
    if xx.size == 0:
        return float("inf")
    vox = np.stack([xx + lo[0], yy + lo[1], zz + lo[2]], axis=1)
    box_lo = np.asarray(grid.origin_m) + vox * grid.cell_m
    box_hi = box_lo + grid.cell_m
    gap = np.maximum(np.maximum(box_lo - p, p - box_hi), 0.0)
    return float(np.sqrt((gap**2).sum(axis=1)).min())


@njit
def _clearance_kernel(occ, nx, ny, nz, cell, ox, oy, oz, pts, reach, out):
    """Per point, the distance to the nearest building voxel box within ``reach`` cells (else inf)."""
    for k in range(pts.shape[0]):
        px = pts[k, 0]
        py = pts[k, 1]
        pz = pts[k, 2]
        vx = int(math.floor((px - ox) / cell))
        vy = int(math.floor((py - oy) / cell))
        vz = int(math.floor((pz - oz) / cell))
        best = np.inf
        for z in range(max(vz - reach, 0), min(vz + reach + 1, nz)):
            gz = max(oz + z * cell - pz, pz - (oz + (z + 1) * cell), 0.0)
            for y in range(max(vy - reach, 0), min(vy + reach + 1, ny)):
                gy = max(oy + y * cell - py, py - (oy + (y + 1) * cell), 0.0)
                row = nx * (y + ny * z)
                for x in range(max(vx - reach, 0), min(vx + reach + 1, nx)):
                    if occ[x + row] == 1:
                        gx = max(ox + x * cell - px, px - (ox + (x + 1) * cell), 0.0)
                        d = math.sqrt(gx * gx + gy * gy + gz * gz)
                        if d < best:
                            best = d
        out[k] = best


def clearances_m(grid: VoxelGrid, points_m, search_m: float) -> np.ndarray:
    """:func:`clearance_m` of many points at once (numba kernel); inf beyond ``search_m``."""
    p = np.ascontiguousarray(_pts(points_m))
    out = np.empty(len(p))
    reach = int(math.ceil(search_m / grid.cell_m)) + 1
    ox, oy, oz = grid.origin_m
    _clearance_kernel(grid.occ.reshape(-1), grid.nx, grid.ny, grid.nz, float(grid.cell_m), ox, oy, oz, p, reach, out)
    out[out > search_m] = np.inf
    return out


def clearance_violations(grid: VoxelGrid, points_m, d_min_m: float) -> list[Violation]:
    """Waypoints closer than ``D_min`` to a building (eq. 12)."""
    c = clearances_m(grid, points_m, d_min_m)
    return [Violation("clearance", int(i), float(c[i]), float(d_min_m)) for i in np.flatnonzero(c < d_min_m - 1e-9)]


def pitch_deg(points_m) -> np.ndarray:
    """Pitch of each segment (eq. 13), degrees; +-90 for vertical segments."""
    d = np.diff(_pts(points_m), axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    return np.degrees(np.arctan2(d[:, 2], horiz))


def yaw_deg(points_m) -> np.ndarray:
    """Horizontal turning angle at each interior waypoint (eq. 14), degrees.

    Angle between the horizontal projections of consecutive segments that move
    horizontally; vertical segments carry no heading and are skipped, so a turn
    is measured between the headings on either side of them.
    """
    d = np.diff(_pts(points_m), axis=0)[:, :2]
    n = np.hypot(d[:, 0], d[:, 1])
    h = d[n > 1e-9] / n[n > 1e-9, None]
    if len(h) < 2:
        return np.zeros(0)
    cos = np.clip((h[1:] * h[:-1]).sum(axis=1), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def pitch_violations(points_m, max_pitch_deg: float, vertical_ok: bool = True) -> list[Violation]:
    """Segments steeper than ``theta_max`` (eq. 13).

    With ``vertical_ok`` a purely vertical segment is allowed: rotorcraft climb and
    descend vertically, and eq. 13 is undefined there (zero horizontal run).
    """
    d = np.diff(_pts(points_m), axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    ang = np.abs(pitch_deg(points_m))
    out = []
    for i, a in enumerate(ang):
        if vertical_ok and horiz[i] < 1e-9:
            continue
        if a > max_pitch_deg + 1e-9:
            out.append(Violation("pitch", i, float(a), float(max_pitch_deg)))
    return out


def yaw_violations(points_m, max_yaw_deg: float) -> list[Violation]:
    """Turns sharper than ``omega_max`` (eq. 14)."""
    return [Violation("yaw", i, float(a), float(max_yaw_deg)) for i, a in enumerate(yaw_deg(points_m)) if a > max_yaw_deg + 1e-9]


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
