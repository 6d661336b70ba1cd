"""A slow, obvious SIPP: the earliest arrival against reserved time windows (never imports uavfire).

States are ``(voxel, safe interval)``, the safe intervals being the gaps between the
merged reserved windows of other flights at that voxel (a plain list, e.g.
:class:`naive_fleet.NaiveReservations` items). A move ``d`` of duration ``tau(d)`` from
``u`` (reached at ``g`` in its interval ``I``) to ``w`` may leave at any ``dep >= g`` with
``[dep, dep + r tau]`` inside ``I``, ``[dep + (1 - r) tau, dep + tau]`` inside a safe
interval of ``w`` (``r = min(1, sqrt(3/4) / |d|)``: the ends are checked while the move is
within ``sqrt(3)/2`` cells of them) and each of the move's further cover voxels
(``cover(d)``: offsets from ``u``) free of reserved windows while the move is within
``sqrt(3)/2`` cells of its centre; touching ends are allowed. Take-off may be held on the
ground. The goal state needs the interval that lasts for ever. A heapq Dijkstra over these
states by arrival time (the earliest arrival dominates: a UAV may always wait) gives the
earliest arrival.

With a yaw limit (``max_yaw_deg``, eq. 14) the state also holds the heading: the last
non-vertical move flown (None before the first); a move may follow it only if the angle
between their horizontal parts is within the limit (vertical moves carry no heading and
always pass). That search is exact in (voxel, interval, heading) space, so its arrival is
a lower bound for a kernel that keeps one parent per (voxel, interval).

The kernel keeps 1e-6 s margins at every interval end, so its arrivals may be a few
microseconds later than these.
"""

from __future__ import annotations

import heapq
import math


def safe_intervals(windows) -> list[tuple[float, float]]:
    """The gaps between the merged closed windows ``[(lo, hi), ...]`` (sorted)."""
    out = []
    start = -math.inf
    for lo, hi in sorted(windows):
        if lo > start:
            out.append((start, lo))
        start = max(start, hi)
    if start < math.inf:
        out.append((start, math.inf))
    return out


def earliest_clear(dep, windows) -> float:
    """Earliest ``d >= dep`` with ``[d + a, d + b]`` overlapping no window ``(lo, hi)`` of
    ``windows = [(lo, hi, a, b), ...]`` (touching allowed)."""
    moved = True
    while moved:
        moved = False
        for lo, hi, a, b in windows:
            if lo < dep + b and hi > dep + a:
                dep = hi - a
                moved = True
    return dep


def chord(d, c):
    """The parameter interval of the move ``s d`` (``s`` in [0, 1]) within ``sqrt(3)/2`` cells of ``c``."""
    ll = sum(x * x for x in d)
    b = sum(d[i] * c[i] for i in range(3))
    root = math.sqrt(max(b * b - ll * (sum(x * x for x in c) - 0.75), 0.0))
    return max(0.0, (b - root) / ll), min(1.0, (b + root) / ll)


def turn_deg(a, b) -> float:
    """Angle between the horizontal parts of moves ``a`` and ``b``, degrees (0 if one is vertical)."""
    na, nb = math.hypot(a[0], a[1]), math.hypot(b[0], b[1])
    if na == 0 or nb == 0:
        return 0.0
    c = (a[0] * b[0] + a[1] * b[1]) / (na * nb)
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def sipp_earliest_arrival(occ, start, goal, moves, tau, windows_at, ready_s, allowed, cover=lambda d: (),
                          vertical_ok=lambda v, d: True, max_yaw_deg=None) -> float:
    """Earliest arrival at ``goal`` (for ever safe from then on); ``inf`` if there is none.

    Parameters
    ----------
    occ : ndarray (nz, ny, nx)
    moves : iterable of (dx, dy, dz)
    tau : callable d -> seconds
    windows_at : callable (x, y, z) -> list of (lo, hi), the other flights' reserved windows
    allowed : callable (occ, v, d) -> bool, the static move rule
    cover : callable d -> offsets of the further voxels the conflict rule checks
    vertical_ok : callable (v, d) -> bool, where a pure vertical move is allowed
    max_yaw_deg : float or None
        The yaw limit (None: none, and the state has no heading)
    """
    nz, ny, nx = occ.shape
    safe = {}

    def intervals(v):
        if v not in safe:
            safe[v] = safe_intervals(windows_at(v))
        return safe[v]

    best = {}
    heap = []
    for i, (lo, hi) in enumerate(intervals(tuple(start))):
        if hi > ready_s:
            g0 = max(ready_s, lo)
            best[(tuple(start), i, None)] = g0
            heapq.heappush(heap, (g0, tuple(start), i, ()))
    done = set()
    while heap:
        g, u, i, hd = heapq.heappop(heap)
        hd = hd or None  # () in the heap: tuples compare, None does not
        if (u, i, hd) in done or g > best[(u, i, hd)]:
            continue
        done.add((u, i, hd))
        hi_u = intervals(u)[i][1]
        if u == tuple(goal) and hi_u == math.inf:
            return g
        for d in moves:
            vertical = d[0] == 0 and d[1] == 0
            if vertical and not vertical_ok(u, d):
                continue
            if max_yaw_deg is not None and hd is not None and turn_deg(hd, d) > max_yaw_deg + 1e-9:
                continue
            nh = None if max_yaw_deg is None else (hd if vertical else tuple(d))
            if not allowed(occ, u, d):
                continue
            w = (u[0] + d[0], u[1] + d[1], u[2] + d[2])
            t = tau(d)
            r = min(1.0, math.sqrt(0.75) / math.sqrt(sum(x * x for x in d)))
            cov = []
            for c in cover(d):
                s0, s1 = chord(d, c)
                cov += [(lo, hi, s0 * t, s1 * t) for lo, hi in windows_at((u[0] + c[0], u[1] + c[1], u[2] + c[2]))]
            for j, (lo, hi) in enumerate(intervals(w)):
                dep = earliest_clear(max(g, lo - (1 - r) * t), cov)
                arr = dep + t
                if arr > hi or dep + r * t > hi_u:
                    continue
                if arr < best.get((w, j, nh), math.inf):
                    best[(w, j, nh)] = arr
                    heapq.heappush(heap, (arr, w, j, nh or ()))
    return math.inf
