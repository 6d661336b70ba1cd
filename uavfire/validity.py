"""Validity of a flight: clearance from obstacles (eq. 12), pitch (eq. 13) and yaw (eq. 14).

One implementation for everything that checks a path: smoothing (which must keep
the limits), the mission checks (which count violations of the flown trajectory)
and the validators of :mod:`uavfire.metrics`. The independent separation checker
(:mod:`uavfire.fleet.check`) deliberately does not use this module.

A segment is **vertical** when its horizontal run is below :data:`VERTICAL_TOL_M`:
eq. 13 is undefined there (zero horizontal run) and exempt, since rotorcraft
climb and descend vertically, and a vertical segment carries no heading for eq. 14.
"""

from __future__ import annotations

import math

import numpy as np

from uavfire._numba import njit
from uavfire.grid import BLOCK_SHIFT, BUILDING, DIRTY_BUILDING, FREE, VoxelGrid, range_clean

#: a segment whose horizontal run is below this (metres) is vertical
VERTICAL_TOL_M = 1e-6
#: slack of the kernels' yaw test (:func:`turn_ok`, cosine units): a turn exactly at the
#: limit (90 deg on the lattice) is in
YAW_COS_TOL = 1e-12


def _pts(points_m) -> np.ndarray:
    return np.asarray(points_m, dtype=np.float64).reshape(-1, 3)


# -- clearance (eq. 12) --------------------------------------------------------------


@njit
def box_gap2(occ, nx, ny, nz, cell, ox, oy, oz, qx, qy, qz, x0, x1, y0, y1, z0, z1, building_only):
    """Smallest squared distance from point ``q`` to the box of a blocked voxel in a range.

    Voxel ``(x, y, z)`` is the box ``[o + x cell, o + (x + 1) cell)`` per axis, so
    the gap along an axis is ``max(lo - q, q - hi, 0)``. Voxels ``x0..x1``,
    ``y0..y1``, ``z0..z1`` (inclusive) are scanned; one outside the grid counts as
    blocked (a caller that wants the outside free clips the range to the grid).
    Inside, ``building_only`` counts only building voxels, else every non-free one.
    ``occ`` is the flat unpadded occupancy ``x + nx (y + ny z)``. Returns inf when
    no voxel of the range is blocked. Any length unit works: pass ``cell = 1`` and a
    zero origin for cell units.
    """
    best = np.inf
    for z in range(z0, z1 + 1):
        gz = max(oz + z * cell - qz, qz - (oz + (z + 1) * cell), 0.0)
        z_in = 0 <= z < nz
        for y in range(y0, y1 + 1):
            gy = max(oy + y * cell - qy, qy - (oy + (y + 1) * cell), 0.0)
            zy_in = z_in and 0 <= y < ny
            for x in range(x0, x1 + 1):
                if zy_in and 0 <= x < nx:
                    o = occ[x + nx * (y + ny * z)]
                    if (o != BUILDING) if building_only else (o == FREE):
                        continue
                gx = max(ox + x * cell - qx, qx - (ox + (x + 1) * cell), 0.0)
                d2 = gx * gx + gy * gy + gz * gz
                if d2 < best:
                    best = d2
    return best


@njit
def _clearances_kernel(occ, nx, ny, nz, cell, ox, oy, oz, pts, reach, out, dirty, shift):
    """Per point, the distance to the nearest building voxel box within ``reach`` cells (else inf).

    A point whose whole range lies in coarse blocks without a building (``dirty``,
    :attr:`uavfire.grid.VoxelGrid.dirty_blocks`) has none in reach: inf without a voxel read.
    """
    for k in range(pts.shape[0]):
        px = pts[k, 0]
        py = pts[k, 1]
        pz = pts[k, 2]
        vx = int(math.floor((px - ox) / cell))
        vy = int(math.floor((py - oy) / cell))
        vz = int(math.floor((pz - oz) / cell))
        # clipped to the grid: outside it there is no building
        x0, x1 = max(vx - reach, 0), min(vx + reach, nx - 1)
        y0, y1 = max(vy - reach, 0), min(vy + reach, ny - 1)
        z0, z1 = max(vz - reach, 0), min(vz + reach, nz - 1)
        if range_clean(dirty, nx, ny, nz, shift, DIRTY_BUILDING, x0, x1, y0, y1, z0, z1):
            out[k] = np.inf
            continue
        d2 = box_gap2(occ, nx, ny, nz, cell, ox, oy, oz, px, py, pz, x0, x1, y0, y1, z0, z1, True)
        out[k] = math.sqrt(d2)


def clearances_m(grid: VoxelGrid, points_m, search_m: float) -> np.ndarray:
    """Distance from each world point to the nearest building voxel (its box, not its centre).

    ``inf`` where no building lies within ``search_m``. No-fly voxels and the
    outside of the grid are not buildings: eq. 12 keeps ``D_min`` from buildings.
    """
    p = np.ascontiguousarray(_pts(points_m))
    out = np.empty(len(p))
    reach = int(math.ceil(search_m / grid.cell_m)) + 1
    ox, oy, oz = grid.origin_m
    _clearances_kernel(grid.occ.reshape(-1), grid.nx, grid.ny, grid.nz, float(grid.cell_m), ox, oy, oz, p, reach,
                       out, grid.dirty_blocks, BLOCK_SHIFT)
    out[out > search_m] = np.inf
    return out


def clearance_m(grid: VoxelGrid, point_m, search_m: float) -> float:
    """:func:`clearances_m` of one point."""
    return float(clearances_m(grid, point_m, search_m)[0])


# -- pitch (eq. 13) and yaw (eq. 14) ---------------------------------------------------


def horizontal_runs_m(points_m) -> np.ndarray:
    """Horizontal length of each segment of a polyline, shape (n-1,)."""
    d = np.diff(_pts(points_m), axis=0)
    return np.hypot(d[:, 0], d[:, 1])


def vertical_segments(points_m) -> np.ndarray:
    """Whether each segment is vertical (horizontal run below :data:`VERTICAL_TOL_M`), shape (n-1,)."""
    return horizontal_runs_m(points_m) < VERTICAL_TOL_M


def pitch_deg(points_m) -> np.ndarray:
    """Pitch of each segment (eq. 13), degrees; +-90 for exactly vertical segments."""
    d = np.diff(_pts(points_m), axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    return np.degrees(np.arctan2(d[:, 2], horiz))


def pitch_profile(points_m) -> tuple[np.ndarray, np.ndarray]:
    """Whether each segment is vertical, and its |pitch| (eq. 13), degrees, shape (n-1,) each.

    :func:`vertical_segments` and ``abs(pitch_deg)`` from one difference and one
    ``hypot`` pass: the checks of a flown trajectory ask for both, and on paths of tens
    of points the repeated numpy calls cost more than the arithmetic.
    """
    d = np.diff(_pts(points_m), axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    return horiz < VERTICAL_TOL_M, np.abs(np.degrees(np.arctan2(d[:, 2], horiz)))


def max_pitch_deg(points_m) -> float:
    """Largest |pitch| over the non-vertical segments (eq. 13; vertical ones are exempt), else 0."""
    p = _pts(points_m)
    if len(p) < 2:
        return 0.0
    vertical, pitch = pitch_profile(p)
    keep = ~vertical
    return float(pitch[keep].max()) if keep.any() else 0.0


@njit
def _turn_cos_kernel(pts, vertical_tol_m):
    """Cosines of the turns of :func:`turns_deg` (clipped to [-1, 1]) and the segment each leads into.

    The numpy version's operations in its order, one pass: per segment the horizontal
    run ``hypot(dx, dy)`` (libm's ``hypot``, as ``np.hypot``); segments with a run of at
    least ``vertical_tol_m`` give unit headings ``(dx / run, dy / run)``; consecutive
    headings ``a``, ``b`` give ``b_x a_x + b_y a_y``. Only exact IEEE operations besides
    ``hypot``, so the cosines are the numpy ones to the bit (tests/naive_flight.py).
    """
    n = pts.shape[0]
    m = max(n - 1, 0)
    hx = np.empty(m)
    hy = np.empty(m)
    seg = np.empty(m, np.int64)
    k = 0
    for i in range(m):
        dx = pts[i + 1, 0] - pts[i, 0]
        dy = pts[i + 1, 1] - pts[i, 1]
        h = math.hypot(dx, dy)
        if h >= vertical_tol_m:
            hx[k] = dx / h
            hy[k] = dy / h
            seg[k] = i
            k += 1
    if k < 2:
        return np.zeros(0), np.zeros(0, np.int64)
    cos = np.empty(k - 1)
    for j in range(k - 1):
        cos[j] = min(max(hx[j + 1] * hx[j] + hy[j + 1] * hy[j], -1.0), 1.0)
    return cos, seg[1:k].copy()


def turns_deg(points_m) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal turning angles (eq. 14), degrees, and the segment each turn leads into.

    The angle is taken between the horizontal headings of consecutive non-vertical
    segments: vertical segments carry no heading and are skipped, so a turn is
    measured between the headings on either side of them.

    Notes
    -----
    The cosines come from one kernel (:func:`_turn_cos_kernel`; this ran ~10,000 times
    a seed as a dozen numpy calls on short paths); ``arccos`` stays numpy's, since the
    angles are compared with the yaw limit.
    """
    cos, into = _turn_cos_kernel(np.ascontiguousarray(_pts(points_m)), VERTICAL_TOL_M)
    return np.degrees(np.arccos(cos)), into


def yaw_deg(points_m) -> np.ndarray:
    """Horizontal turning angle at each turn of a polyline (eq. 14), degrees (:func:`turns_deg`)."""
    return turns_deg(points_m)[0]


def max_yaw_deg(points_m) -> float:
    """Largest turning angle (eq. 14), else 0."""
    y = yaw_deg(points_m)
    return float(y.max()) if y.size else 0.0


def yaw_cos(max_yaw_deg: float) -> float:
    """The cosine a kernel's :func:`turn_ok` compares with (-2: no limit, at 180 deg or more)."""
    return -2.0 if max_yaw_deg >= 180.0 else math.cos(math.radians(max_yaw_deg))


@njit
def turn_ok(hx, hy, ex, ey, cos_lim):
    """Whether leaving along horizontal displacement ``(ex, ey)`` after heading ``(hx, hy)``
    keeps the yaw limit (eq. 14), the kernels' form of :func:`turns_deg`.

    ``(hx, hy)`` is the unit heading of the last non-vertical segment flown, ``(0, 0)``
    when there is none yet; a vertical (or zero) displacement carries no heading and
    always passes, as in :func:`turns_deg`. ``cos_lim`` is :func:`yaw_cos` of the limit.
    Any length unit works (the test is on the angle only).
    """
    h = math.sqrt(ex * ex + ey * ey)
    if h < 1e-9 or (hx == 0.0 and hy == 0.0):
        return True
    return hx * ex + hy * ey >= (cos_lim - YAW_COS_TOL) * h
