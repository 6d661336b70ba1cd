"""Path smoothing with a uniform cubic B-spline (section 4.2, eq. 17; docs/fleet.md "Smoothing").

Pipeline for one timed grid path:

1. **Split** at anchors: the ends, every hover-wait waypoint, and both ends of
   every vertical segment. Vertical segments (take-off climbs, final descents,
   altitude-shift connectors) stay as they are: rotorcraft climb vertically, eq.
   13 is undefined there (zero horizontal run) and exempt, and rounding the
   corner between a vertical climb and level flight would create exactly the
   steep-but-not-vertical segments eq. 13 forbids.
2. **Key points** of each remaining run by line-of-sight pruning: from a key
   point, the next is the farthest waypoint whose chord is clear and no steeper
   than allowed.
3. **Spline**: the key points are the control points of a uniform cubic
   B-spline (eq. 17), each end tripled so the curve starts and ends on the
   anchors; sampled densely, then resampled at a fixed arc-length spacing.
4. **Checks** on the sampled polyline: clearance (every point at least half a
   cell from any non-free voxel box of the inflated planning grid, so the curve
   never enters an occupied voxel and keeps D_min from the buildings), pitch
   (eq. 13, non-vertical segments) and yaw (eq. 14) within the UAV's own limits
   ``uav.max_pitch_deg`` and ``uav.max_yaw_deg``, never relaxed.
5. **Refine** where a check fails: the grid waypoints around the failure become
   control points too (the curve hugs the polyline); after ``max_refine``
   attempts the failing key interval keeps the polyline and the two sides are
   smoothed on their own.
6. **Retime**: horizontal speed <= cruise, vertical <= ascent / descent per
   sample segment (equal to eq. 9 on level and vertical segments; the rule every
   trajectory is timed by, :meth:`UAVSpec.segment_times_s`), waits kept at their anchors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavfire._numba import njit
from uavfire.grid import BLOCK_SHIFT, DIRTY_NONFREE, FREE, VoxelGrid, range_clean
from uavfire.metrics import path_length_m
from uavfire.uav import UAVSpec
from uavfire.validity import VERTICAL_TOL_M, box_gap2, max_pitch_deg, max_yaw_deg, pitch_deg, turns_deg, vertical_segments

#: uniform cubic B-spline basis matrix of eq. 17 (rows: powers 1, x, x^2, x^3)
BSPLINE_M = np.array([[1.0, 4.0, 1.0, 0.0], [-3.0, 0.0, 3.0, 0.0], [3.0, -6.0, 3.0, 0.0], [-1.0, 3.0, -3.0, 1.0]]) / 6.0


@njit
def _voxels_free(occ, nx, ny, nz, x0, x1, y0, y1, z0, z1):
    """True if voxels ``x0..x1, y0..y1, z0..z1`` (inclusive) all lie inside the grid and are free."""
    if x0 < 0 or y0 < 0 or z0 < 0 or x1 >= nx or y1 >= ny or z1 >= nz:
        return False
    for z in range(z0, z1 + 1):
        for y in range(y0, y1 + 1):
            row = nx * (y + ny * z)
            for x in range(x0, x1 + 1):
                if occ[row + x] != FREE:
                    return False
    return True


@njit
def _clear_kernel(occ, nx, ny, nz, pts, step, r, dirty, shift):
    """Index of the first polyline segment with a point closer than ``r`` to a
    non-free voxel box, or -1.

    ``pts`` are in cell units relative to the grid origin; each segment is
    checked at sub-steps of at most ``step`` cells. ``occ`` is the flat unpadded
    occupancy; outside the grid counts as blocked (:func:`uavfire.validity.box_gap2`).

    The sub-steps of a segment are taken in groups spanning about one cell: a group
    whose box (its first and last sub-step, widened by ``r``) lies in clean coarse
    blocks (``dirty``, blocks of ``2**shift`` voxels), or else whose box's own voxels
    are all free, is clear without a distance computed.
    Every sub-step lies in that box (the sub-steps are monotone in each coordinate) and
    every voxel it would scan lies in the widened box, so the answer is the one the
    sub-step scan alone gives; only the work changes (most sub-steps fly in open air).
    """
    n = pts.shape[0]
    r2 = r * r
    for k in range(max(n - 1, 1)):
        if n == 1:
            ax, ay, az = pts[0, 0], pts[0, 1], pts[0, 2]
            bx, by, bz = ax, ay, az
        else:
            ax, ay, az = pts[k, 0], pts[k, 1], pts[k, 2]
            bx, by, bz = pts[k + 1, 0], pts[k + 1, 1], pts[k + 1, 2]
        ll = np.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
        m = max(1, int(np.ceil(ll / step)))
        group = max(1, int(m / max(ll, 1e-12)))  # sub-steps per cell of segment
        s0 = 0
        while s0 <= m:
            s1 = min(s0 + group, m)
            f0 = s0 / m
            f1 = s1 / m
            px0 = ax + f0 * (bx - ax)
            py0 = ay + f0 * (by - ay)
            pz0 = az + f0 * (bz - az)
            px1 = ax + f1 * (bx - ax)
            py1 = ay + f1 * (by - ay)
            pz1 = az + f1 * (bz - az)
            x0 = int(np.floor(min(px0, px1) - r))
            x1 = int(np.floor(max(px0, px1) + r))
            y0 = int(np.floor(min(py0, py1) - r))
            y1 = int(np.floor(max(py0, py1) + r))
            z0 = int(np.floor(min(pz0, pz1) - r))
            z1 = int(np.floor(max(pz0, pz1) + r))
            # the coarse blocks first, then the few voxels of the box itself (a shortest path
            # hugs the inflated buildings, so its blocks are often dirty and its voxels free)
            if not (range_clean(dirty, nx, ny, nz, shift, DIRTY_NONFREE, x0, x1, y0, y1, z0, z1)
                    or _voxels_free(occ, nx, ny, nz, x0, x1, y0, y1, z0, z1)):
                for s in range(s0, s1 + 1):
                    f = s / m
                    qx = ax + f * (bx - ax)
                    qy = ay + f * (by - ay)
                    qz = az + f * (bz - az)
                    d2 = box_gap2(occ, nx, ny, nz, 1.0, 0.0, 0.0, 0.0, qx, qy, qz,
                                  int(np.floor(qx - r)), int(np.floor(qx + r)), int(np.floor(qy - r)),
                                  int(np.floor(qy + r)), int(np.floor(qz - r)), int(np.floor(qz + r)), False)
                    if d2 < r2:
                        return k
            s0 = s1 + 1
    return -1


@njit
def _cell_units(pts_m, origin_m, cell_m):
    """World points in cell units from the grid origin, ``(p - o) / cell`` per coordinate
    (the numpy expression, one pass: it ran twice per smoothing attempt)."""
    q = np.empty_like(pts_m)
    for i in range(pts_m.shape[0]):
        for k in range(3):
            q[i, k] = (pts_m[i, k] - origin_m[k]) / cell_m
    return q


@njit
def _clear_world_kernel(occ, nx, ny, nz, pts_m, origin_m, cell_m, dirty, shift):
    """:func:`_clear_kernel` of a world polyline at half a cell, sub-steps of 0.1 cell."""
    return _clear_kernel(occ, nx, ny, nz, _cell_units(pts_m, origin_m, cell_m), 0.1, 0.5 - 1e-9, dirty, shift)


@njit
def _keys_kernel(occ, nx, ny, nz, pts_m, q, pitch_lim_deg, vertical_tol_m, dirty, shift):
    """Key points of a run by line-of-sight pruning: from each key, the farthest next
    point whose chord keeps the pitch limit (eq. 13; a vertical chord is exempt, as in
    :func:`uavfire.validity.max_pitch_deg`) and half a cell of clearance (:func:`_clear_kernel`).

    ``pts_m`` are the run's world points, ``q`` the same in cell units from the grid
    origin. Returns the key indices, the ends included. One kernel, because the greedy
    asks ~n chords per key: in Python that was a third of a large-city run.
    """
    n = pts_m.shape[0]
    out = np.empty(n, np.int64)
    out[0] = 0
    no = 1
    seg = np.empty((2, 3))
    i = 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n:
            dx = pts_m[j + 1, 0] - pts_m[i, 0]
            dy = pts_m[j + 1, 1] - pts_m[i, 1]
            dz = pts_m[j + 1, 2] - pts_m[i, 2]
            horiz = math.hypot(dx, dy)
            if horiz >= vertical_tol_m and abs(math.degrees(math.atan2(dz, horiz))) > pitch_lim_deg + 1e-9:
                break
            seg[0] = q[i]
            seg[1] = q[j + 1]
            if _clear_kernel(occ, nx, ny, nz, seg, 0.1, 0.5 - 1e-9, dirty, shift) >= 0:
                break
            j += 1
        out[no] = j
        no += 1
        i = j
    return out[:no]


@dataclass
class PathStats:
    """Length (eq. 6), time (eq. 8), max pitch (eq. 13) and yaw (eq. 14) of a trajectory."""

    length_m: float
    duration_s: float
    arrival_s: float
    max_pitch_deg: float
    max_yaw_deg: float


@dataclass
class SmoothResult:
    """A smoothed trajectory and what smoothing did.

    Attributes
    ----------
    points_m : ndarray (m, 3)
        World points; a hover wait is a repeated point.
    times_s : ndarray (m,)
        Time at each point (:meth:`UAVSpec.segment_times_s`, plus waits).
    before, after : PathStats
        The grid path and the smoothed curve.
    n_key_points : int
        Control points used (before end tripling).
    n_refined : int
        Refinements (control points added around a failed check).
    n_polyline : int
        Key intervals that kept the grid polyline.
    """

    points_m: np.ndarray
    times_s: np.ndarray
    before: PathStats
    after: PathStats
    n_key_points: int = 0
    n_refined: int = 0
    n_polyline: int = 0


def _basis(per_piece: int) -> np.ndarray:
    """``[1 x x^2 x^3] M`` at ``per_piece + 1`` points of a piece, shape (1, k, 4) (cached)."""
    b = _BASES.get(per_piece)
    if b is None:
        x = np.linspace(0.0, 1.0, per_piece + 1)
        b = _BASES[per_piece] = (np.stack([np.ones_like(x), x, x**2, x**3], axis=1) @ BSPLINE_M)[None]
    return b


_BASES: dict = {}
#: control-point windows of :func:`_bspline_points` by piece count, shape (n_piece, 4)
_WINDOWS: dict = {}
_WINDOWS_MAX = 512
#: samples per spline piece of :meth:`_Smoother.run` (:func:`bspline_curve`'s default)
_PER_PIECE = 16


def bspline_curve(ctrl: np.ndarray, per_piece: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Points of the uniform cubic B-spline with control points ``ctrl`` (eq. 17).

    Piece ``i`` is ``C(x) = [1 x x^2 x^3] M [P_i .. P_{i+3}]`` for ``x`` in [0, 1].
    Returns the points and, for each, the index of its piece.
    """
    pts = _bspline_points(np.asarray(ctrl, dtype=np.float64), per_piece)
    return pts, _piece_of(np.arange(len(pts)), per_piece)


def _bspline_points(ctrl: np.ndarray, per_piece: int) -> np.ndarray:
    """The points of :func:`bspline_curve` (float64 control points), without the piece index."""
    n_piece = len(ctrl) - 3
    win = _WINDOWS.get(n_piece)
    if win is None:  # cached: building it cost more than the product
        if len(_WINDOWS) >= _WINDOWS_MAX:  # bounded: an entry holds 32 bytes a piece
            _WINDOWS.clear()
        win = _WINDOWS[n_piece] = np.arange(n_piece)[:, None] + np.arange(4)
    # every piece at once: window i holds P_i .. P_{i+3}; (n_piece, k, 3)
    seg = _basis(per_piece) @ ctrl[win]
    # a piece's first point is the previous piece's last: kept once
    return np.concatenate([seg[0], seg[1:, 1:].reshape(-1, 3)])


def _piece_of(k, per_piece: int):
    """The piece of point ``k`` of :func:`bspline_curve`: piece 0 holds points ``0..per_piece``,
    piece ``i > 0`` the ``per_piece`` points after piece ``i - 1``'s (works on arrays too)."""
    return np.maximum(k - 1, 0) // per_piece


def _resample(dense: np.ndarray, spacing_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points at a fixed arc-length spacing along a dense polyline (ends kept).

    Returns the points and, for each, the index of the dense point before it
    (:func:`_resample_kernel`).
    """
    return _resample_kernel(np.ascontiguousarray(dense, dtype=np.float64), float(spacing_m))


@njit
def _resample_kernel(dense, spacing_m):
    """:func:`_resample` in one kernel (it ran ~2,000 times a run as a dozen numpy calls).

    Repeated points (closer than 1e-12) are dropped; the arc length is the running sum of
    the segment lengths; samples ``i * total / m`` for ``i < m`` and ``total`` itself,
    ``m = ceil(total / spacing_m)``, are interpolated linearly on the arc length, to the
    bit as ``np.interp`` per coordinate and ``searchsorted(arc, s, "right") - 1`` for the
    index would (tests/naive_flight.py), in one pass rather than four searches.
    """
    n = dense.shape[0]
    keep = np.empty(n, np.bool_)
    keep[0] = True
    for i in range(1, n):
        dx = dense[i, 0] - dense[i - 1, 0]
        dy = dense[i, 1] - dense[i - 1, 1]
        dz = dense[i, 2] - dense[i - 1, 2]
        keep[i] = math.sqrt(dx * dx + dy * dy + dz * dz) > 1e-12
    idx_map = np.nonzero(keep)[0]
    d = dense[idx_map]
    nd = d.shape[0]
    arc = np.empty(nd)
    arc[0] = 0.0
    acc = 0.0
    for i in range(1, nd):
        dx = d[i, 0] - d[i - 1, 0]
        dy = d[i, 1] - d[i - 1, 1]
        dz = d[i, 2] - d[i - 1, 2]
        acc += math.sqrt(dx * dx + dy * dy + dz * dz)
        arc[i] = acc
    total = arc[nd - 1]
    if total <= 0:
        return d[:1].copy(), idx_map[:1]
    m = max(1, int(math.ceil(total / spacing_m - 1e-9)))
    step = total / m
    out = np.empty((m + 1, 3))
    idx = np.empty(m + 1, np.int64)
    # one walk for the three coordinates and the index: the samples rise and ``arc`` does
    # not fall, so the segment of sample i is found from sample i - 1's. Per coordinate the
    # value is np.interp's (numba's facsimile of numpy's arr_interp): the segment ``j`` is
    # the last with ``arc[j] <= s``; at the end or on a knot the knot's value, else
    # ``slope (s - arc[j]) + f[j]`` (from the other end if that is nan)
    j = 0
    for i in range(m + 1):
        x = i * step if i < m else total
        while j + 1 < nd and arc[j + 1] <= x:
            j += 1
        idx[i] = j
        if j == nd - 1 or arc[j] == x:
            for k in range(3):
                out[i, k] = d[j, k]
            continue
        for k in range(3):
            slope = (d[j + 1, k] - d[j, k]) / (arc[j + 1] - arc[j])
            v = slope * (x - arc[j]) + d[j, k]
            if np.isnan(v):
                v = slope * (x - arc[j + 1]) + d[j + 1, k]
                if np.isnan(v) and d[j, k] == d[j + 1, k]:
                    v = d[j, k]
            out[i, k] = v
    out[0] = d[0]
    out[m] = d[nd - 1]
    return out, idx_map[idx]


class _Smoother:
    """State shared by the run-level steps of :func:`smooth_path`."""

    def __init__(self, grid: VoxelGrid, uav: UAVSpec, spacing_m: float, max_refine: int):
        self.grid = grid
        self.uav = uav
        self.spacing_m = spacing_m
        self.max_refine = max_refine
        self.occ = grid.occ.reshape(-1)
        self.dirty = grid.dirty_blocks
        self.origin = np.asarray(grid.origin_m, dtype=np.float64)
        self._dims = (int(grid.nx), int(grid.ny), int(grid.nz))
        self.n_refined = 0
        self.n_polyline = 0
        self.n_keys = 0

    def first_unclear(self, pts_m: np.ndarray) -> int:
        """First segment of a world polyline closer than half a cell to a non-free voxel, or -1."""
        return int(_clear_world_kernel(self.occ, *self._dims, np.ascontiguousarray(pts_m), self.origin,
                                       float(self.grid.cell_m), self.dirty, BLOCK_SHIFT))

    def keys(self, pts: np.ndarray, pitch_lim: float) -> list[int]:
        """Line-of-sight pruning: indices of key points of a run (ends included, :func:`_keys_kernel`)."""
        q = _cell_units(np.ascontiguousarray(pts), self.origin, float(self.grid.cell_m))
        return _keys_kernel(self.occ, *self._dims, np.ascontiguousarray(pts), q,
                            float(pitch_lim), VERTICAL_TOL_M, self.dirty, BLOCK_SHIFT).tolist()

    def run(self, pts: np.ndarray, depth: int = 0) -> np.ndarray:
        """Smoothed samples of one run of grid points (no vertical segment inside)."""
        if len(pts) <= 2:
            return pts.copy()
        # the UAV's own limits (eq. 13, 14), never relaxed to the grid path's: where the
        # curve cannot keep them, the polyline is kept there, and a polyline that breaks
        # one is a constraint violation of the mission, not a looser limit
        pitch_lim = self.uav.max_pitch_deg
        yaw_lim = self.uav.max_yaw_deg
        keys = self.keys(pts, pitch_lim)
        if len(keys) == 2:  # straight: the chord is the path
            self.n_keys += 2
            return _resample(pts[[0, -1]], self.spacing_m)[0]
        fail_q = None
        for attempt in range(self.max_refine + 1):
            ctrl = pts[[keys[0], keys[0], *keys, keys[-1], keys[-1]]]  # each end tripled
            dense = _bspline_points(ctrl, _PER_PIECE)  # the piece index only where a check fails
            samples, di = _resample(dense, self.spacing_m)
            samples[0], samples[-1] = pts[0], pts[-1]  # the anchors exactly, not 1 ulp off
            bad = self.first_unclear(samples)
            if bad < 0:
                p = max_pitch_deg(samples)
                y = max_yaw_deg(samples)
                if p <= pitch_lim + 1e-6 and y <= yaw_lim + 1e-6:
                    self.n_keys += len(keys)
                    return samples
                bad = self._first_angle_failure(samples, pitch_lim, yaw_lim)
            # piece i is shaped by control points i .. i+3, i.e. keys i-2 .. i+1
            i = int(_piece_of(int(di[min(bad, len(di) - 1)]), _PER_PIECE))
            q = min(max(i - 1, 0), len(keys) - 2)  # key interval nearest the failure
            fail_q = q
            lo_k = keys[max(q - 1, 0)]
            hi_k = keys[min(q + 2, len(keys) - 1)]
            dense_keys = sorted(set(keys) | set(range(lo_k, hi_k + 1)))
            if dense_keys == keys:
                break
            keys = dense_keys
            self.n_refined += 1
        # keep the polyline on the failing key interval; smooth both sides on their own
        a, b = keys[fail_q], keys[fail_q + 1]
        self.n_polyline += 1
        if depth > 8:
            return pts.copy()
        left = self.run(pts[: a + 1], depth + 1) if a > 0 else pts[:1]
        mid = pts[a : b + 1]
        right = self.run(pts[b:], depth + 1) if b < len(pts) - 1 else pts[-1:]
        return np.vstack([left, mid[1:], right[1:]])

    @staticmethod
    def _first_angle_failure(samples: np.ndarray, pitch_lim: float, yaw_lim: float) -> int:
        """First sample segment whose pitch or turn breaks its limit (0 if none)."""
        pitch = np.abs(pitch_deg(samples))
        badp = np.nonzero(~vertical_segments(samples) & (pitch > pitch_lim + 1e-6))[0]
        cand = [int(badp[0])] if badp.size else []
        turn, into = turns_deg(samples)
        bady = np.nonzero(turn > yaw_lim + 1e-6)[0]
        if bady.size:
            cand.append(int(into[bady[0]]))
        return min(cand) if cand else 0


def smooth_path(grid: VoxelGrid, path_vox, uav: UAVSpec, wait_s=None, t0_s: float = 0.0, spacing_m: float = 1.0,
                max_refine: int = 3) -> SmoothResult:
    """Smooth a timed grid path (module docstring; Notes: eq. 17, eq. 13, eq. 14, eq. 8-9).

    Parameters
    ----------
    grid : VoxelGrid
    path_vox : array (n, 3)
        Voxel waypoints (a legal grid path).
    uav : UAVSpec
        Speeds (eq. 9) and the pitch / yaw limits.
    wait_s : array (n,), optional
        Wait before leaving each waypoint; ``wait_s[0]`` is a ground hold (it
        delays take-off), the others are hover waits (the curve passes through
        those waypoints and stops there).
    t0_s : float
        Ready time; take-off is at ``t0_s + wait_s[0]``.
    spacing_m : float
        Sample spacing of the curve.
    max_refine : int
        Refinements per failing spot before the polyline is kept there.

    Returns
    -------
    SmoothResult

    Notes
    -----
    The smoothed curve keeps at least half a cell of clearance from every
    non-free voxel at every checked point (sub-steps of 0.1 cell); it therefore
    never enters an occupied voxel. Where it keeps pitch and yaw within the UAV's
    limits it replaces the polyline; elsewhere the polyline stays (a legal path of
    the motion model keeps pitch by construction; a turn sharper than the yaw limit
    stays a violation, which the mission reports as ``constraint_violation``).
    """
    if not spacing_m > 0:
        raise ValueError(f"spacing_m must be > 0; got {spacing_m!r}")
    vox = np.asarray(path_vox, dtype=np.int64).reshape(-1, 3)
    n = len(vox)
    wait = np.zeros(n) if wait_s is None else np.asarray(wait_s, dtype=np.float64).reshape(-1)
    if len(wait) != n:
        raise ValueError(f"wait_s has {len(wait)} entries for {n} waypoints")
    pts = grid.voxel_to_world(vox).reshape(-1, 3)
    sm = _Smoother(grid, uav, spacing_m, max_refine)
    takeoff = float(t0_s + wait[0])
    # grid trajectory (before)
    seg_grid = uav.segment_times_s(pts)
    t_grid = takeoff + np.concatenate([[0.0], np.cumsum(seg_grid + np.concatenate([[0.0], wait[1:-1]])
                                                        if n > 1 else np.zeros(0))])
    before = PathStats(path_length_m(pts), float(t_grid[-1] - takeoff), float(t_grid[-1]), max_pitch_deg(pts),
                       max_yaw_deg(pts))
    if n < 2:
        return SmoothResult(pts.copy(), t_grid, before, before)
    vertical = vertical_segments(pts)
    anchor = np.zeros(n, bool)
    anchor[[0, -1]] = True
    anchor[1:-1] |= wait[1:-1] > 0
    anchor[:-1] |= vertical
    anchor[1:] |= vertical
    idx = np.nonzero(anchor)[0]
    pieces = [pts[:1]]
    stops = []  # (index into the output, wait) of hover waits
    out_len = 1
    for a, b in zip(idx[:-1], idx[1:]):
        if b == a + 1 and vertical[a]:
            run = pts[a : b + 1]
        else:
            run = sm.run(pts[a : b + 1])
        pieces.append(run[1:])
        out_len += len(run) - 1
        if b < n - 1 and wait[b] > 0:
            stops.append((out_len - 1, wait[b]))
    curve = np.vstack(pieces)
    seg = uav.segment_times_s(curve)
    extra = np.zeros(len(curve))
    for k, w in stops:
        extra[k] = w
    # hover waits: a repeated point, the second one after the wait. The times are one
    # running sum (take-off, then each segment and each wait in flight order), as before
    hover = extra > 0
    hover[0] = False
    reps = 1 + hover.astype(np.int64)
    out = np.repeat(curve, reps, axis=0)
    steps = np.empty(len(out))
    steps[0] = takeoff
    first = np.cumsum(reps) - reps  # index in ``out`` of each curve point's (first) copy
    steps[first[1:]] = seg
    steps[first[hover] + 1] = extra[hover]
    times = np.cumsum(steps)
    after = PathStats(path_length_m(out), float(times[-1] - takeoff), float(times[-1]), max_pitch_deg(out), max_yaw_deg(out))
    return SmoothResult(out, times, before, after, sm.n_keys, sm.n_refined, sm.n_polyline)
