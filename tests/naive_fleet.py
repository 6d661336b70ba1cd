"""Slow, obvious references for the fleet kernels (layout: see reference.py; never
import uavfire.fleet kernels).

- :func:`min_flight_time_s`: SIPP's optimum without reservations, the eq. 9 flight
  time minimised over the allowed moves (heapq Dijkstra of :mod:`reference`).
- :class:`NaiveReservations`: a plain list of ``(voxel, lo, hi, owner)``; a flight
  reserves every voxel of the grid whose centre is within the radius of a segment.
- :func:`naive_first_conflict`: loops over segments and the whole list.
- :func:`naive_min_separation`: brute-force continuous-time pairwise distance.
- :func:`numpy_expanded`: a timed path's arrivals and expanded entries with whole-array
  numpy (the code :meth:`uavfire.fleet.TimedPath.expanded` ran before its kernel).
"""

from __future__ import annotations

import math

import numpy as np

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
                        if _point_segment_distance(self.centre((x, y, z)), a, b) <= self.radius:
                            self.items.append(((x, y, z), ta, tb, owner))

    def reserved(self, v, ta, tb, ignore):
        """Whether voxel ``v`` holds an interval of another owner overlapping (ta, tb)."""
        return any(w == v and lo < tb and ta < hi and owner not in ignore for (w, lo, hi, owner) in self.items)


def naive_first_conflict(res: NaiveReservations, voxels, times, ignore=()):
    """First segment index whose end voxels are reserved during it, or -1."""
    for k in range(len(voxels) - 1):
        if res.reserved(tuple(voxels[k]), times[k], times[k + 1], ignore) or \
                res.reserved(tuple(voxels[k + 1]), times[k], times[k + 1], ignore):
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
    """Arrival time at each waypoint (eq. 8-9 plus waits): segment times from the world
    centres, then ``arr[0] + cumsum(seg + wait of the waypoint left)``."""
    vox = np.asarray(vox, np.float64)
    pts = np.asarray(origin_m) + (vox + 0.5) * cell_m
    d = np.diff(pts, axis=0)
    seg = np.sqrt((d**2).sum(axis=1)) / np.where(d[:, 2] > 0, ascent_mps, np.where(d[:, 2] < 0, descent_mps,
                                                                                   cruise_mps))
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
