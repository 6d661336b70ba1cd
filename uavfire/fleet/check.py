"""Independent separation check of timed trajectories (eq. 12; docs/fleet.md).

It knows nothing of reservations or voxels beyond the occupancy: each UAV is a
piecewise-linear function of time through its timed points. Before its first
time it is on its pad (not in the airspace); after its last it hovers there (on
station at the fire) until the mission's last time. Time is sampled at steps of
at most ``dt_s`` (0.1 s), plus every waypoint time of every UAV; at every sample
each pair of airborne UAVs must be at least ``D_min`` apart. Because every
waypoint time is a sample, both UAVs move linearly between two samples and the
closest approach inside each step is computed exactly, so a fast crossing
between samples (two UAVs at 23 m/s close 4.6 m in 0.1 s) is not missed. Each trajectory is
also sampled in space (steps of at most ``cell / 10``) and every sample must lie
in a free voxel.

Layout: :func:`check_separation` validates its input and flattens it; two kernels
do the work, :func:`_obstacle_kernel` (one trajectory's space samples against the
occupancy) and :func:`_separation_kernel` (the merged time grid, the positions and
every pair's closest approach). Both repeat the float operations of the numpy
formulation they replaced in its order (``np.interp``'s formula and clamping, sums of
squares as ``(x*x + y*y) + z*z``, no fused multiply-add), so their results are the same
to the bit; ``tests/naive_fleet.py`` keeps that formulation as the reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavfire._numba import njit
from uavfire.grid import FREE, NO_FLY, VoxelGrid

#: distances are compared with this tolerance (metres): float noise, not physics
TOL_M = 1e-6


@dataclass(frozen=True)
class SeparationViolation:
    """One broken check.

    ``kind`` is ``separation`` (two UAVs closer than ``limit_m``: ``uav_b`` the
    other one, ``value_m`` the smallest distance, ``t_s`` when) or ``obstacle``
    (a trajectory sample in a non-free voxel: ``uav_b = -1``, ``value_m`` the
    occupancy code). ``n_samples`` counts the offending samples.
    """

    kind: str
    uav_a: int
    uav_b: int
    t_s: float
    value_m: float
    limit_m: float
    x_m: float
    y_m: float
    z_m: float
    n_samples: int = 1


def check_separation(trajectories, d_min_m: float, grid: VoxelGrid | None = None, dt_s: float = 0.1,
                     end_s: float | None = None, hold_s: float = np.inf) -> list[SeparationViolation]:
    """Violations of UAV-UAV separation (eq. 12) and obstacle contact.

    Parameters
    ----------
    trajectories : sequence of (t_s, points_m)
        One per UAV (index = UAV number): times (n,) non-decreasing, world points (n, 3).
    d_min_m : float
        Required pairwise distance.
    grid : VoxelGrid, optional
        When given, every trajectory must stay in free voxels.
    dt_s : float
        Largest time step (<= 0.1 s).
    end_s : float, optional
        End of the mission (default: the last time of any UAV, plus ``hold_s`` when finite).
    hold_s : float
        How long each UAV stays at its last point (on station) before it leaves the
        airspace; by default it stays for good.

    Returns
    -------
    list of SeparationViolation
        One per offending pair (its closest approach) and per trajectory that
        touches an occupied voxel (its first sample there).

    Notes
    -----
    Eq. 12: ``|p_i(t) - p_j(t)| >= D_min`` for every pair of airborne UAVs at
    every time, checked exactly between samples (module docstring).
    """
    if not d_min_m > 0:
        raise ValueError(f"d_min_m must be > 0; got {d_min_m!r}")
    if not 0 < dt_s <= 0.1:
        raise ValueError(f"dt_s must be in (0, 0.1]; got {dt_s!r}")
    trajs = []
    for t, p in trajectories:
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        if len(t) != len(p) or len(t) == 0:
            raise ValueError("each trajectory needs as many times as points, at least one")
        if not (np.isfinite(t).all() and np.isfinite(p).all()):
            raise ValueError("trajectory times and points must be finite")  # a NaN would hide a violation
        if np.any(np.diff(t) < 0):
            raise ValueError("trajectory times must be non-decreasing")
        trajs.append((t, np.ascontiguousarray(p)))
    out: list[SeparationViolation] = []
    if grid is not None:
        # the scalars as numpy computes them (a float32 cell divides in float32), then widened
        step_m = float(grid.cell_m / 10.0)
        origin_m = np.asarray(grid.origin_m, dtype=np.float64)
        for a, (t, p) in enumerate(trajs):
            n_bad, t_bad, code, x, y, z = _obstacle_kernel(t, p, step_m, origin_m, float(grid.cell_m), grid.occ,
                                                           FREE, NO_FLY)
            if n_bad:
                out.append(SeparationViolation("obstacle", a, -1, t_bad, float(code), 0.0, x, y, z, n_bad))
    if len(trajs) < 2:
        return out
    t_lo = min(t[0] for t, _ in trajs)
    hold = float(hold_s) if np.isfinite(hold_s) else 0.0
    t_hi = max(t[-1] for t, _ in trajs) + hold if end_s is None else float(end_s)
    n_grid = max(int(np.ceil((t_hi - t_lo) / dt_s)) + 1, 0)  # none when the mission ends before it starts
    start = np.cumsum([0] + [len(t) for t, _ in trajs]).astype(np.int64)
    t_all_s = np.concatenate([t for t, _ in trajs])
    p_all_m = np.concatenate([p for _, p in trajs])
    pair_ix, pair_val = _separation_kernel(t_all_s, p_all_m, start, float(t_lo), float(t_hi), n_grid, float(dt_s),
                                           float(hold_s), float(d_min_m - TOL_M))
    for (a, b, n_bad), (tk, d, x, y, z) in zip(pair_ix.tolist(), pair_val.tolist()):
        out.append(SeparationViolation("separation", a, b, tk, d, float(d_min_m), x, y, z, n_bad))
    return out


@njit
def _lerp(x, x0, x1, y0, y1, slope):
    """``np.interp``'s value at ``x`` strictly between knots ``x0 < x1`` (values ``y0``, ``y1``,
    ``slope = (y1 - y0) / (x1 - x0)``).

    numpy's formula (``numpy/_core/src/multiarray/compiled_base.c``), operation for
    operation: ``slope * (x - x0) + y0``, retried from the right knot when that is NaN.
    """
    y = slope * (x - x0) + y0
    if np.isnan(y):
        y = slope * (x - x1) + y1
        if np.isnan(y) and y0 == y1:
            y = y0
    return y


@njit
def _bracket(x, xp):
    """numpy's bisection: the last index ``j`` with ``xp[j] <= x`` (``xp`` non-decreasing, so
    of duplicate knots the later one), -1 when there is none."""
    lo, hi = 0, len(xp)
    while lo < hi:
        mid = lo + ((hi - lo) >> 1)
        if x >= xp[mid]:
            lo = mid + 1
        else:
            hi = mid
    return lo - 1


@njit
def _interp(x, xp, fp):
    """``np.interp(x, xp, fp)`` of one ``x``, clamped at both ends (``xp`` non-decreasing)."""
    n = len(xp)
    if n == 1 or x > xp[n - 1]:
        return fp[n - 1]
    if x < xp[0]:
        return fp[0]
    j = _bracket(x, xp)
    if j == n - 1 or xp[j] == x:  # at a knot: its value, never the formula
        return fp[j]
    return _lerp(x, xp[j], xp[j + 1], fp[j], fp[j + 1], (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]))


@njit
def _voxel_code(x_m, y_m, z_m, origin_m, cell_m, occ, outside):
    """The occupancy of the voxel ``floor((q - origin_m) / cell_m)`` holding a world point
    (``VoxelGrid.world_to_voxel``), ``outside`` when it is not in the grid."""
    nz, ny, nx = occ.shape
    vx = np.int64(np.floor((x_m - origin_m[0]) / cell_m))
    vy = np.int64(np.floor((y_m - origin_m[1]) / cell_m))
    vz = np.int64(np.floor((z_m - origin_m[2]) / cell_m))
    if 0 <= vx < nx and 0 <= vy < ny and 0 <= vz < nz:
        return np.int64(occ[vz, vy, vx])
    return np.int64(outside)


@njit
def _obstacle_kernel(t_s, pts_m, step_m, origin_m, cell_m, occ, free, outside):
    """The space samples of one trajectory in non-free voxels: ``(n_bad, t_s, code, x_m, y_m, z_m)``.

    The samples are ``p[0]`` and, along each segment ``k``, ``p[k] + (i / m_k) (p[k + 1] - p[k])``
    for ``i = 1 .. m_k``, ``m_k = max(1, ceil(length_k / step_m))``. The first one in a
    voxel whose code is not ``free`` is reported, its time interpolated along the arc
    length (of the samples, against that of the waypoints); ``n_bad = 0`` when none is.
    """
    n = len(pts_m)
    qx, qy, qz = pts_m[0, 0], pts_m[0, 1], pts_m[0, 2]
    code = _voxel_code(qx, qy, qz, origin_m, cell_m, occ, outside)
    n_bad = 0 if code == free else 1
    bad_arc_m, bad_code, bx, by, bz = 0.0, code, qx, qy, qz
    arc_m = 0.0  # along the samples, kept up to the first offending one
    for k in range(n - 1):
        sx = pts_m[k + 1, 0] - pts_m[k, 0]
        sy = pts_m[k + 1, 1] - pts_m[k, 1]
        sz = pts_m[k + 1, 2] - pts_m[k, 2]
        m = np.int64(max(1.0, np.ceil(math.sqrt((sx * sx + sy * sy) + sz * sz) / step_m)))
        for i in range(1, m + 1):
            f = i / m
            px = pts_m[k, 0] + f * sx
            py = pts_m[k, 1] + f * sy
            pz = pts_m[k, 2] + f * sz
            if n_bad == 0:
                dx, dy, dz = px - qx, py - qy, pz - qz
                arc_m += math.sqrt((dx * dx + dy * dy) + dz * dz)
            code = _voxel_code(px, py, pz, origin_m, cell_m, occ, outside)
            if code != free:
                if n_bad == 0:
                    bad_arc_m, bad_code, bx, by, bz = arc_m, code, px, py, pz
                n_bad += 1
            qx, qy, qz = px, py, pz
    if n_bad == 0 or n == 1:
        return n_bad, t_s[0], bad_code, bx, by, bz
    arc_wp_m = np.empty(n)  # the waypoints' arc lengths: the knots of the time
    arc_wp_m[0] = 0.0
    for k in range(n - 1):
        sx = pts_m[k + 1, 0] - pts_m[k, 0]
        sy = pts_m[k + 1, 1] - pts_m[k, 1]
        sz = pts_m[k + 1, 2] - pts_m[k, 2]
        arc_wp_m[k + 1] = arc_wp_m[k] + math.sqrt((sx * sx + sy * sy) + sz * sz)
    return n_bad, _interp(bad_arc_m, arc_wp_m, t_s), bad_code, bx, by, bz


@njit
def _merge_sorted(a, b):
    """The values of two non-decreasing arrays, repeats kept, in one non-decreasing array."""
    out = np.empty(len(a) + len(b))
    i = j = 0
    for k in range(len(out)):
        if j == len(b) or i < len(a) and a[i] <= b[j]:
            out[k] = a[i]
            i += 1
        else:
            out[k] = b[j]
            j += 1
    return out


@njit
def _separation_kernel(t_all_s, p_all_m, start, t_lo_s, t_hi_s, n_grid, dt_s, hold_s, limit_m):
    """Every pair of UAVs closer than ``limit_m`` at some time (eq. 12).

    UAV ``a`` is ``t_all_s[start[a]:start[a + 1]]``, ``p_all_m[...]`` (times non-decreasing).
    The time samples are ``t_lo_s + i dt_s`` (``i < n_grid``), every waypoint time and
    ``t_hi_s``, sorted, unique, up to ``t_hi_s``; UAV ``a`` is airborne at the samples in
    ``[t_a[0], t_a[-1] + hold_s]``, at its position interpolated as ``np.interp`` does.
    Between two samples where both of a pair are airborne the closest approach is
    exact: ``|r0 + s (r1 - r0)|`` minimised over ``s`` in ``[0, 1]``.

    Returns ``(ix, val)``, one row per offending pair in ``(a, b)`` order:
    ``ix = (a, b, n_samples)``, ``val = (t_s, distance_m, x_m, y_m, z_m)`` at the
    pair's closest approach (``a``'s position then).
    """
    n_uav = len(start) - 1
    merged = np.empty(n_grid)
    for i in range(n_grid):
        merged[i] = t_lo_s + i * dt_s
    merged = _merge_sorted(merged, np.full(1, t_hi_s))
    for a in range(n_uav):  # every input is sorted: merging is sorting, without its n log n
        merged = _merge_sorted(merged, t_all_s[start[a]:start[a + 1]])
    ts = np.empty(len(merged))  # the time samples (s)
    n = 0
    for v in merged:
        if not v <= t_hi_s:
            break
        if n == 0 or v != ts[n - 1]:
            ts[n] = v
            n += 1
    # each UAV's airborne samples [lo, hi) and its positions there
    lo = np.empty(n_uav, np.int64)
    hi = np.empty(n_uav, np.int64)
    pos = np.empty((n_uav, n, 3))
    for a in range(n_uav):
        t = t_all_s[start[a]:start[a + 1]]
        p = p_all_m[start[a]:start[a + 1]]
        t_end = t[-1] + hold_s
        k = 0
        while k < n and ts[k] < t[0]:
            k += 1
        lo[a] = k
        j = 0  # np.interp's bracket of ts[k]: the last knot at or before it
        j_slope = -1  # the knot interval whose slopes are in slope (numpy, too, computes them once)
        slope = np.empty(3)
        while k < n and ts[k] <= t_end:
            x = ts[k]
            while j + 1 < len(t) and t[j + 1] <= x:
                j += 1
            if j == len(t) - 1 or t[j] == x:  # at a knot or past the last one: that point
                for c in range(3):
                    pos[a, k, c] = p[j, c]
            else:
                if j != j_slope:
                    for c in range(3):
                        slope[c] = (p[j + 1, c] - p[j, c]) / (t[j + 1] - t[j])
                    j_slope = j
                for c in range(3):
                    pos[a, k, c] = _lerp(x, t[j], t[j + 1], p[j, c], p[j + 1, c], slope[c])
            k += 1
        hi[a] = k
    n_pair = n_uav * (n_uav - 1) // 2
    ix = np.empty((n_pair, 3), np.int64)
    val = np.empty((n_pair, 5))
    n_out = 0
    for a in range(n_uav):
        for b in range(a + 1, n_uav):
            k0 = max(lo[a], lo[b])
            k1 = min(hi[a], hi[b])
            if k0 >= k1:
                continue
            n_bad = 0
            best = np.inf
            k_best = -1
            s_best = 0.0
            rx = pos[a, k0, 0] - pos[b, k0, 0]
            ry = pos[a, k0, 1] - pos[b, k0, 1]
            rz = pos[a, k0, 2] - pos[b, k0, 2]
            for k in range(k0, k1):
                d = math.sqrt((rx * rx + ry * ry) + rz * rz)
                s = 0.0
                if k + 1 < k1:
                    # both move linearly to the next sample: the exact closest approach of the step
                    qx = pos[a, k + 1, 0] - pos[b, k + 1, 0]
                    qy = pos[a, k + 1, 1] - pos[b, k + 1, 1]
                    qz = pos[a, k + 1, 2] - pos[b, k + 1, 2]
                    dx, dy, dz = qx - rx, qy - ry, qz - rz
                    dd = (dx * dx + dy * dy) + dz * dz
                    if dd > 0:
                        s = -((rx * dx + ry * dy) + rz * dz) / dd
                    if s < 0.0:
                        s = 0.0
                    elif s > 1.0:
                        s = 1.0
                    ex, ey, ez = rx + s * dx, ry + s * dy, rz + s * dz
                    d_step = math.sqrt((ex * ex + ey * ey) + ez * ez)
                    if d_step <= d:
                        d = d_step
                    rx, ry, rz = qx, qy, qz
                if d < limit_m:
                    n_bad += 1
                if d < best:
                    best, k_best, s_best = d, k, s
            if n_bad == 0:
                continue
            tk = ts[k_best] + (s_best * (ts[k_best + 1] - ts[k_best]) if k_best + 1 < k1 else 0.0)
            ix[n_out, 0], ix[n_out, 1], ix[n_out, 2] = a, b, n_bad
            val[n_out, 0], val[n_out, 1] = tk, best
            t = t_all_s[start[a]:start[a + 1]]
            for c in range(3):
                val[n_out, 2 + c] = _interp(tk, t, p_all_m[start[a]:start[a + 1], c])
            n_out += 1
    return ix[:n_out], val[:n_out]
