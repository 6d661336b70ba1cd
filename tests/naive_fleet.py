"""Slow, obvious references for the fleet kernels (layout: see reference.py; never
import uavfire.fleet kernels).

- :func:`min_flight_time_s`: SIPP's optimum without reservations, the eq. 9 flight
  time minimised over the allowed moves (heapq Dijkstra of :mod:`reference`).
- :class:`NaiveReservations`: a plain list of ``(voxel, lo, hi, owner)``; a flight
  reserves every voxel of the grid whose centre is within the radius of a segment, for
  the time it is within the radius on that segment (constant velocity per segment).
- :func:`naive_first_conflict`: loops over segments, their ends (and a given cover), each
  checked while the segment is within ``sqrt(3)/2`` cells of it, and the whole list.
- :func:`naive_min_separation`: brute-force continuous-time pairwise distance.
- :func:`numpy_expanded`: a timed path's arrivals and expanded entries with whole-array
  numpy (the code :meth:`uavfire.fleet.TimedPath.expanded` ran before its kernel).


- :func:`numpy_check_separation`: the independent checker (``uavfire.fleet.check``) as
  numpy array operations, the formulation its kernels replaced and must match to the bit.
"""

from __future__ import annotations

import math

import numpy as np

from naive_flight import curve_segment_times_s
from reference import GRID26, box_free, move_time_s, shortest_path


def min_flight_time_s(occ, start, goal, cell_m, cruise_mps, ascent_mps, descent_mps, moves=GRID26,
                      allowed=box_free) -> float:
    """Minimum flight time (eq. 8-9, no waits) from ``start`` to ``goal``; inf if unreachable."""
    def cost(v, m, g):
        return move_time_s(m, cell_m, cruise_mps, ascent_mps, descent_mps)

    return shortest_path(occ, start, goal, moves, allowed, cost)[0]


def _point_segment_distance(c, a, b):
    ab = [b[i] - a[i] for i in range(3)]
    ll = sum(x * x for x in ab)
    s = 0.0
    if ll > 0:
        s = sum((c[i] - a[i]) * ab[i] for i in range(3)) / ll
        s = min(1.0, max(0.0, s))
    return math.dist(c, [a[i] + s * ab[i] for i in range(3)])


class NaiveReservations:
    def __init__(self, shape_zyx, cell_m, radius_m, origin_m=(0.0, 0.0, 0.0)):
        self.nz, self.ny, self.nx = shape_zyx
        self.cell = cell_m
        self.radius = radius_m
        self.origin = origin_m
        self.items = []  # (voxel (x, y, z), lo, hi, owner)

    def centre(self, v):
        return [self.origin[i] + (v[i] + 0.5) * self.cell for i in range(3)]

    def insert(self, points, times, owner, hold_end=math.inf):
        segs = [(points[k], points[k + 1], times[k], times[k + 1]) for k in range(len(points) - 1)]
        if hold_end > times[-1]:
            segs.append((points[-1], points[-1], times[-1], hold_end))
        for a, b, ta, tb in segs:
            for z in range(self.nz):
                for y in range(self.ny):
                    for x in range(self.nx):
                        c = self.centre((x, y, z))
                        if _point_segment_distance(c, a, b) <= self.radius:
                            lo, hi = _time_window(a, b, ta, tb, c, self.radius)
                            self.items.append(((x, y, z), lo, hi, owner))

    def reserved(self, v, ta, tb, ignore):
        """Whether voxel ``v`` holds an interval of another owner overlapping (ta, tb)."""
        return any(w == v and lo < tb and ta < hi and owner not in ignore for (w, lo, hi, owner) in self.items)


def _time_window(a, b, ta, tb, c, rho):
    """When a point flying ``a -> b`` from ``ta`` to ``tb`` at constant velocity is within ``rho``
    of ``c`` (the caller knows it comes that close): the roots of ``|a + s (b - a) - c| = rho``
    clipped to ``[0, 1]``, as times. A hover, or a span without end, is the whole span."""
    d = [b[i] - a[i] for i in range(3)]
    ll = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    if ll == 0 or tb == math.inf:
        return ta, tb
    bb = (c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1] + (c[2] - a[2]) * d[2]
    q = (a[0] - c[0]) ** 2 + (a[1] - c[1]) ** 2 + (a[2] - c[2]) ** 2 - rho * rho
    root = math.sqrt(max(bb * bb - ll * q, 0.0))
    s0 = min(1.0, max(0.0, (bb - root) / ll))
    s1 = max(s0, min(1.0, (bb + root) / ll))
    lo = ta + s0 * (tb - ta) if s0 > 0 else ta
    hi = ta + s1 * (tb - ta) if s1 < 1 else tb
    return lo, max(lo, hi)


def naive_first_conflict(res: NaiveReservations, voxels, times, ignore=(), cover=lambda d: (), min_end_frac=0.0):
    """First segment index one of whose voxels is reserved while the segment is near it, or -1.

    The voxels of a segment are its ends and ``cover(d)`` (offsets from its start; none
    for unit moves); each is checked while the segment (voxel centres, in cells) is within
    ``sqrt(3)/2`` cells of its centre, an end at least ``min_end_frac`` of the span; a
    hover for its whole span."""
    rho = math.sqrt(0.75)
    for k in range(len(voxels) - 1):
        a, b = tuple(voxels[k]), tuple(voxels[k + 1])
        ta, tb = times[k], times[k + 1]
        if a == b or tb == math.inf:
            if res.reserved(a, ta, tb, ignore):
                return k
            continue
        length = math.dist(a, b)
        r = min(1.0, max(rho / length, min_end_frac))
        checks = [(a, ta, tb if r >= 1 else ta + r * (tb - ta)), (b, ta if r >= 1 else tb - r * (tb - ta), tb)]
        d = tuple(b[i] - a[i] for i in range(3))
        for off in cover(d):
            c = tuple(a[i] + off[i] for i in range(3))
            checks.append((c, *_time_window(a, b, ta, tb, c, rho)))
        if any(res.reserved(v, lo, hi, ignore) for v, lo, hi in checks):
            return k
    return -1


def _pos(traj, t):
    ts, ps = traj
    if t <= ts[0]:
        return list(ps[0])
    if t >= ts[-1]:
        return list(ps[-1])
    for k in range(len(ts) - 1):
        if ts[k] <= t <= ts[k + 1]:
            f = 0.0 if ts[k + 1] == ts[k] else (t - ts[k]) / (ts[k + 1] - ts[k])
            return [ps[k][i] + f * (ps[k + 1][i] - ps[k][i]) for i in range(3)]
    return list(ps[-1])


def naive_min_separation(trajs, dt=0.01):
    """Smallest distance between any two airborne UAVs, sampled every ``dt`` seconds.

    A UAV is airborne from its first time on and holds its last point afterwards.
    """
    t0 = min(t[0] for t, _ in trajs)
    t1 = max(t[-1] for t, _ in trajs)
    best = math.inf
    n = int(math.ceil((t1 - t0) / dt)) + 1
    for i in range(n + 1):
        t = min(t0 + i * dt, t1)
        live = [k for k, (ts, _) in enumerate(trajs) if t >= ts[0]]
        for a in range(len(live)):
            for b in range(a + 1, len(live)):
                best = min(best, math.dist(_pos(trajs[live[a]], t), _pos(trajs[live[b]], t)))
    return best


def naive_segment_cover(d):
    """The fewest voxel offsets that, with the ends, cover the segment ``0 -> d`` within
    ``sqrt(3)/2`` cells: every centre of the bounding box scanned (x, then y, then z), each
    one's parameter chord, then a greedy sweep taking the first chord reaching farthest."""
    ll = sum(c * c for c in d)
    if ll == 0:
        return []
    rho2 = 0.75
    cands = []
    for cx in range(min(d[0], 0), max(d[0], 0) + 1):
        for cy in range(min(d[1], 0), max(d[1], 0) + 1):
            for cz in range(min(d[2], 0), max(d[2], 0) + 1):
                b = d[0] * cx + d[1] * cy + d[2] * cz
                disc = b * b - ll * (cx * cx + cy * cy + cz * cz - rho2)
                if disc < 0:
                    continue
                s0, s1 = max(0.0, (b - math.sqrt(disc)) / ll), min(1.0, (b + math.sqrt(disc)) / ll)
                if s0 <= s1:
                    cands.append((s0, s1, (cx, cy, cz)))
    taken = {(0, 0, 0), tuple(d)}
    cur, goal = math.sqrt(rho2 / ll), 1.0 - math.sqrt(rho2 / ll)
    out = []
    while cur < goal:
        best = max((c for c in cands if c[0] <= cur and c[2] not in taken), key=lambda c: c[1])
        out.append(best[2])
        taken.add(best[2])
        cur = best[1]
    return [list(c) for c in sorted(out)]


def naive_stand_off_goals(occ, cell_m, goal, n, min_sep_m, d_min_m, base=None, search_cells=16):
    """The fleet's goals around one fire, the slow way (docs/fleet.md "Goals"): every free voxel
    within ``search_cells`` per axis, ordered by distance to the goal, then height difference,
    then y, x and z; taken greedily when it is not the base, more than ``min_sep_m`` from every
    goal taken, and (when the box holds a building at all) at least as far from every building
    box as the goal is, up to ``d_min_m``. Returns the goals (the extra ones from the farthest
    from the base) or None when fewer than ``n`` exist."""
    nz, ny, nx = len(occ), len(occ[0]), len(occ[0][0])
    gx, gy, gz = goal
    box = [(x, y, z) for x in range(max(gx - search_cells, 0), min(gx + search_cells, nx - 1) + 1)
           for y in range(max(gy - search_cells, 0), min(gy + search_cells, ny - 1) + 1)
           for z in range(max(gz - search_cells, 0), min(gz + search_cells, nz - 1) + 1)]
    buildings = [(x, y, z) for z in range(nz) for y in range(ny) for x in range(nx) if occ[z][y][x] == 1]
    box_has_building = any(occ[z][y][x] == 1 for x, y, z in box)

    def clearance(v):  # centre of voxel v to the nearest building box, inf beyond d_min_m
        c = [(v[k] + 0.5) * cell_m for k in range(3)]
        best = math.inf
        for b in buildings:
            gap = [max(b[k] * cell_m - c[k], c[k] - (b[k] + 1) * cell_m, 0.0) for k in range(3)]
            best = min(best, math.sqrt(sum(g * g for g in gap)))
        return best if best <= d_min_m else math.inf

    def d2(a, b):
        return sum((a[k] - b[k]) ** 2 for k in range(3))

    need = min(clearance(goal), d_min_m)
    sep2 = (min_sep_m / cell_m) ** 2
    cand = sorted((v for v in box if occ[v[2]][v[1]][v[0]] == 0),
                  key=lambda v: (math.sqrt(d2(v, goal)), abs(v[2] - gz), v[1], v[0], v[2]))
    out = [tuple(goal)]
    for v in cand:
        if len(out) == n:
            break
        if base is not None and v == tuple(base):
            continue
        if any(d2(v, o) <= sep2 for o in out):
            continue
        if box_has_building and clearance(v) < need - 1e-9:
            continue
        out.append(v)
    if len(out) < n:
        return None
    if base is not None:
        out[1:] = sorted(out[1:], key=lambda v: -math.sqrt(d2(v, base)))
    return out


def numpy_arrivals(vox, wait_s, ready_s, origin_m, cell_m, cruise_mps, ascent_mps, descent_mps):
    """Arrival time at each waypoint (eq. 8-9 as a speed envelope, plus waits): segment times from the world
    centres, then ``arr[0] + cumsum(seg + wait of the waypoint left)``."""
    vox = np.asarray(vox, np.float64)
    pts = np.asarray(origin_m) + (vox + 0.5) * cell_m
    seg = curve_segment_times_s(pts, cruise_mps, ascent_mps, descent_mps)  # the speed envelope of eq. 8-9
    arr = np.empty(len(vox))
    arr[0] = ready_s + wait_s[0]
    if len(seg):
        arr[1:] = arr[0] + np.cumsum(seg + np.concatenate([[0.0], wait_s[1:-1]]))
    return arr


def numpy_expanded(vox, wait_s, arr, hold_s, nx, ny):
    """``(padded_vox, t_s, wp)``: an entry per arrival, one more at the end of each inner
    hover wait, and one ``hold_s`` after the last arrival when ``hold_s > 0``; padded flat
    indices with a one-voxel border."""
    vox = np.asarray(vox, np.int64)
    n = len(vox)
    hover = np.zeros(n, bool)
    hover[1:n - 1] = wait_s[1:n - 1] > 0
    reps = 1 + hover.astype(np.int64)
    wp = np.repeat(np.arange(n), reps)
    t = np.repeat(arr, reps)
    second = np.zeros(len(wp), bool)
    starts = np.cumsum(reps) - reps
    second[starts[hover] + 1] = True
    t[second] += wait_s[wp[second]]
    if hold_s > 0:
        wp = np.append(wp, n - 1)
        t = np.append(t, arr[-1] + hold_s)
    v = vox[wp]
    pv = (v[:, 0] + 1) + (nx + 2) * ((v[:, 1] + 1) + (ny + 2) * (v[:, 2] + 1))
    return pv, t, wp


def numpy_check_separation(trajectories, d_min_m, grid=None, dt_s=0.1, end_s=None, hold_s=np.inf):
    """``check_separation``'s violations as tuples ``(kind, uav_a, uav_b, t_s, value_m, limit_m,
    x_m, y_m, z_m, n_samples)``, computed with whole-array numpy operations (np.interp for the
    positions, np.unique for the merged time grid); ``grid`` needs only ``occ``, ``cell_m`` and
    ``origin_m``. The rules are those of the module docstring of ``uavfire.fleet.check``."""
    free, outside, tol_m = 0, 2, 1e-6
    trajs = []
    for t, p in trajectories:
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        assert len(t) == len(p) and len(t) > 0 and not np.any(np.diff(t) < 0)
        trajs.append((t, p))
    out = []
    if grid is not None:
        for a, (t, p) in enumerate(trajs):
            v = _numpy_obstacle_violation(a, t, p, grid, free, outside)
            if v is not None:
                out.append(v)
    if len(trajs) < 2:
        return out

    def positions(t_s, pts, ts):  # clamped at both ends; duplicate times keep the later point
        return np.stack([np.interp(ts, t_s, pts[:, k]) for k in range(3)], axis=1)

    t_lo = min(t[0] for t, _ in trajs)
    hold = float(hold_s) if np.isfinite(hold_s) else 0.0
    t_hi = max(t[-1] for t, _ in trajs) + hold if end_s is None else float(end_s)
    n = int(np.ceil((t_hi - t_lo) / dt_s)) + 1
    ts = np.unique(np.concatenate([t_lo + np.arange(n) * dt_s, *[t for t, _ in trajs], [t_hi]]))
    ts = ts[ts <= t_hi]
    pos = [positions(t, p, ts) for t, p in trajs]
    live = [(ts >= t[0]) & (ts <= t[-1] + hold_s) for t, _ in trajs]
    for a in range(len(trajs)):
        for b in range(a + 1, len(trajs)):
            both = live[a] & live[b]
            if not both.any():
                continue
            r = pos[a] - pos[b]
            r0, r1 = r[:-1], r[1:]
            dr = r1 - r0
            dd = (dr**2).sum(axis=1)
            s = np.where(dd > 0, -(r0 * dr).sum(axis=1) / np.where(dd > 0, dd, 1.0), 0.0)
            s = np.clip(s, 0.0, 1.0)
            d = np.sqrt(((r0 + s[:, None] * dr) ** 2).sum(axis=1))
            step_live = both[:-1] & both[1:]
            d_pt = np.sqrt((r**2).sum(axis=1))
            d = np.where(step_live, d, np.inf)
            d = np.minimum(d, np.where(both[:-1], d_pt[:-1], np.inf))
            d = np.append(d, d_pt[-1] if both[-1] else np.inf)
            bad = d < d_min_m - tol_m
            if bad.any():
                k = int(np.argmin(d))
                tk = ts[k] + (s[k] * (ts[k + 1] - ts[k]) if k < len(s) and step_live[k] else 0.0)
                x, y, z = positions(*trajs[a], np.array([tk]))[0]
                out.append(("separation", a, b, float(tk), float(d[k]), float(d_min_m), float(x), float(y),
                            float(z), int(bad.sum())))
    return out


def _numpy_obstacle_violation(a, t, p, grid, free, outside):
    step = grid.cell_m / 10.0
    # segment k sampled at p[k] + (i / m_k) seg_k, i = 1..m_k, m_k = ceil(length / step), after p[0]
    seg = np.diff(p, axis=0)
    m = np.maximum(1, np.ceil(np.sqrt((seg**2).sum(axis=1)) / step)).astype(np.int64)
    k = np.repeat(np.arange(len(seg)), m)
    i = np.arange(len(k)) - np.repeat(np.cumsum(m) - m, m) + 1
    q = np.vstack([p[:1], p[k] + (i / m[k])[:, None] * seg[k]])
    v = np.floor((q - np.asarray(grid.origin_m)) / grid.cell_m).astype(np.int64)
    nz, ny, nx = grid.occ.shape
    inside = (v >= 0).all(axis=1) & (v < np.array([nx, ny, nz])).all(axis=1)
    occ = np.full(len(q), outside, np.int64)
    vi = v[inside]
    occ[inside] = grid.occ[vi[:, 2], vi[:, 1], vi[:, 0]]
    bad = occ != free
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    # time of the sample: interpolate along the cumulative arc length
    arc = np.concatenate([[0.0], np.cumsum(np.sqrt((np.diff(q, axis=0) ** 2).sum(axis=1)))])
    arc_wp = np.concatenate([[0.0], np.cumsum(np.sqrt((np.diff(p, axis=0) ** 2).sum(axis=1)))])
    tk = float(np.interp(arc[k], arc_wp, t)) if len(p) > 1 else float(t[0])
    x, y, z = q[k]
    return ("obstacle", a, -1, tk, float(occ[k]), 0.0, float(x), float(y), float(z), int(bad.sum()))
