"""Space-time reservations of planned flights (section 2.2, 4.3; docs/fleet.md).

Layout (all flat arrays, so kernels can read them):

- an open-addressing hash from the *padded* flat voxel index (the index of
  :attr:`uavfire.grid.VoxelGrid.padded`) to the head of that voxel's list of
  reserved time intervals: ``keys`` (int64, ``-1`` = empty slot) and ``heads``;
- a node pool of intervals: ``lo_s``, ``hi_s`` (closed interval, seconds),
  ``owner`` (int64, one id per flight) and ``nxt`` (next node or ``-1``).

A flight flies each segment at constant velocity (the speed envelope of eq. 8-9,
:mod:`uavfire.flight_time`). It reserves every voxel whose *centre* lies within
``radius_m`` of one of its segments, for the time it is within ``radius_m`` of that
centre on that segment (its *window*: the chord of the segment inside the ball, a
parameter interval ``[s0, s1]``, mapped to ``[t_a + s0 T, t_a + s1 T]``); after its last
waypoint it hovers there until the end of the mission (``hi_s = inf``). Consecutive
intervals of one owner on one voxel are merged on insertion, so a tube costs one
node per voxel in the common case. (Until the eleventh sitting a voxel was held for
the whole segment: a 250 m chord out of the take-off column held the column top for
the chord's 11 s, and the next UAV waited for it on the ground; docs/fleet.md.)

Conflict rule: a timed segment ``(v_a, t_a) -> (v_b, t_b)`` of a new flight
conflicts when a voxel of its *cover*, during that voxel's window, holds an interval
``[lo, hi]`` of another owner with ``lo < w_1`` and ``w_0 < hi`` (touching ends do not
conflict). The cover is ``v_a`` and ``v_b`` and, for a segment longer than one cell in
some axis (a pitch-limited lattice move spans up to 3 cells, an RRT* chord tens), the
fewest further voxels whose centres are, together with the ends, within ``sqrt(3)/2``
cells of every point of the segment (:func:`segment_cover`). A cover voxel's window is
the time the segment is within ``sqrt(3)/2`` cells of its centre: ``[t_a, t_a + r T]``
for ``v_a`` and ``[t_b - r T, t_b]`` for ``v_b`` with ``r = min(1, sqrt(3/4) / l)`` (``l``
the length in cells), the chord's for the others; a hover (``v_a = v_b``) is checked
for its whole span (:func:`_cover_window`; the reserving side: :func:`_ball_window`).

Why this is sound: let the new UAV be at ``q`` on its segment at time ``t`` and
an earlier one at ``p`` with ``|p - q| < D_min``. Some voxel ``c`` of the cover has
its centre within ``sqrt(3)/2`` cells of ``q``, and ``t`` lies in ``c``'s window (the
windows are where that holds, and the cover covers the segment); so
``|p - c| < D_min + sqrt(3)/2 * cell``. A radius at least that large reserves
``c`` at time ``t`` (``p`` is within the radius then, so ``t`` is in its window), and
the conflict is seen. Points that are not voxel centres (a smoothed curve sampled every
``l`` metres, checked as the voxels it passes) add ``l / 2``: a point of the curve is
within ``l / 2`` of the nearer sample, whose voxel is an end of the segment; so there
each end's window covers at least half the segment (``min_end_frac = 0.5`` of
:meth:`Reservations.first_conflict`). :func:`required_radius_m` gives the radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from uavfire._numba import njit
from uavfire.grid import VoxelGrid

#: the node pool's arrays (used up to ``meta[1]``)
_NODE_ARRAYS = ("nxt", "lo_s", "hi_s", "owner")

#: hash multiplier (Fibonacci hashing: 2**64 / golden ratio)
_HASH_MUL = np.uint64(11400714819323198485)


def required_radius_m(d_min_m: float, cell_m: float, max_segment_m: float | None = None) -> float:
    """Reservation radius that makes the conflict rule sound (module docstring).

    Parameters
    ----------
    d_min_m : float
        UAV-UAV separation (eq. 12).
    cell_m : float
        Voxel edge.
    max_segment_m : float, optional
        Longest segment of a *non-grid* trajectory that will be checked against
        the table (e.g. the smoothing sample spacing); None for grid paths only.
    """
    r = d_min_m + 0.5 * math.sqrt(3.0) * cell_m
    if max_segment_m is not None:
        r += 0.5 * float(max_segment_m)
    return r


@njit
def _hash_slot(keys, key, shift):
    """Slot holding ``key`` or the empty slot where it would go (linear probing)."""
    mask = keys.size - 1
    h = np.int64((np.uint64(key) * _HASH_MUL) >> np.uint64(shift))
    while True:
        k = keys[h]
        if k == key or k == -1:
            return h
        h = (h + 1) & mask


@njit
def _rehash_kernel(old_keys, old_heads, keys, heads, shift):
    """Move every used slot of the old table into the (empty) new one."""
    for i in range(old_keys.size):
        k = old_keys[i]
        if k != -1:
            h = _hash_slot(keys, k, shift)
            keys[h] = k
            heads[h] = old_heads[i]


@njit
def _count_live_kernel(keys, heads, nxt, hi_s, t_cut):
    """Voxels with an interval ending after ``t_cut``, and such intervals."""
    nk = 0
    nn = 0
    for h in range(keys.size):
        if keys[h] == -1:
            continue
        node = heads[h]
        any_live = False
        while node >= 0:
            if hi_s[node] > t_cut:
                nn += 1
                any_live = True
            node = nxt[node]
        if any_live:
            nk += 1
    return nk, nn


@njit
def _compact_kernel(keys, heads, nxt, lo_s, hi_s, own, t_cut, new_keys, new_heads, new_nxt, new_lo, new_hi,
                    new_own, new_shift):
    """Copy the intervals ending after ``t_cut`` into empty new arrays, each voxel's list
    in its order (newest first); returns ``(voxels, intervals)`` kept."""
    nk = 0
    nn = 0
    for h in range(keys.size):
        key = keys[h]
        if key == -1:
            continue
        node = heads[h]
        first = -1
        prev = -1
        while node >= 0:
            if hi_s[node] > t_cut:
                new_lo[nn] = lo_s[node]
                new_hi[nn] = hi_s[node]
                new_own[nn] = own[node]
                new_nxt[nn] = -1
                if prev >= 0:
                    new_nxt[prev] = nn
                else:
                    first = nn
                prev = nn
                nn += 1
            node = nxt[node]
        if first >= 0:
            s = _hash_slot(new_keys, key, new_shift)
            new_keys[s] = key
            new_heads[s] = first
            nk += 1
    return nk, nn


@njit
def _tube_bound(ax, ay, az, bx, by, bz, radius, cell, nbox):
    """At most how many voxels (so intervals, and new hash keys) one segment's tube can add.

    The smaller of the clipped index box ``nbox`` and a volume bound: the voxels whose
    centres lie within ``radius`` of the segment have disjoint cubes that all lie within
    ``radius + sqrt(3)/2 cell`` of it, so no more of them fit than the volume of that
    capsule over ``cell**3``. The box alone grows with the cube of a long diagonal
    chord's length (RRT*'s shortcut paths: one return flight asked for 2.5 M slots and
    the table grew to 8 M, 128 MB of hash for 16 k voxels, copied again by each snapshot),
    the tube only linearly.
    """
    r = radius + 0.5 * math.sqrt(3.0) * cell
    ln = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    vol = math.pi * r * r * ln + 4.0 / 3.0 * math.pi * r * r * r
    return min(nbox, int(vol / (cell * cell * cell) * (1.0 + 1e-9)) + 1)


@njit(inline="always")
def _axis_range(a, d, c, r, lo, hi):
    """``[lo, hi]`` cut to the parameters ``s`` with ``|a + s d - c| <= r`` (one coordinate of
    a segment against a slab around ``c``); empty (``lo > hi``) when none."""
    if d == 0.0:
        if abs(a - c) > r:
            return 1.0, 0.0
        return lo, hi
    s1 = (c - r - a) / d
    s2 = (c + r - a) / d
    return max(lo, min(s1, s2)), min(hi, max(s1, s2))


@njit(inline="always")
def _ball_window(ax, ay, az, dx, dy, dz, ll, cx, cy, cz, r2, ta, tb):
    """The times ``[wa, wb]`` within ``[ta, tb]`` at which a point flying ``a -> a + d`` at
    constant velocity is within ``sqrt(r2)`` of ``c`` (the caller knows it comes that close).

    The points ``a + s d`` with ``|a + s d - c|^2 <= r2`` are one parameter interval
    (a line meets a ball in a chord): ``s = (b -+ sqrt(b^2 - ll (|a - c|^2 - r2))) / ll``
    with ``b = (c - a) . d``. A hover (``ll = 0``) or an unbounded span (the hold on
    station) is the whole span. Rounding never narrows it below the closest point: the
    discriminant is clamped at 0.
    """
    if ll == 0.0 or not (tb < np.inf):
        return ta, tb
    b = (cx - ax) * dx + (cy - ay) * dy + (cz - az) * dz
    q = (ax - cx) ** 2 + (ay - cy) ** 2 + (az - cz) ** 2 - r2
    root = math.sqrt(max(b * b - ll * q, 0.0))
    s0 = min(1.0, max(0.0, (b - root) / ll))
    s1 = max(s0, min(1.0, (b + root) / ll))
    span = tb - ta
    wa = ta + s0 * span if s0 > 0.0 else ta
    wb = ta + s1 * span if s1 < 1.0 else tb
    return wa, max(wa, wb)


@njit
def _insert_kernel(keys, heads, nxt, lo_s, hi_s, own, meta, shift, pts, t_s, hold_end_s, owner,
                   radius, cell, ox, oy, oz, nx, ny, nz, k0):
    """Reserve the tube of one timed polyline, from its segment ``k0`` on.

    ``pts`` (n, 3) world metres with times ``t_s`` (n,); the last point is held
    until ``hold_end_s``. Voxels whose centre lies within ``radius`` of a
    segment get that segment's time span. ``meta = [n_keys, n_nodes]`` is
    updated in place.

    Each voxel gets the segment's time span only while the flight is within ``radius`` of
    its centre (:func:`_ball_window`, the module docstring).

    Returns
    -------
    k, need
        ``(n, 0)`` when every segment is in; otherwise the first segment ``k`` that
        might not fit (its :func:`_tube_bound` ``need`` exceeds the free nodes, or
        would fill the hash beyond half) and nothing of it is written: the caller
        grows the table (:meth:`Reservations._reserve`) and calls again from ``k``.
        The table is sized by what a path actually adds, not by a bound over the
        whole path.
    """
    n = pts.shape[0]
    px = nx + 2
    py = ny + 2
    r2 = radius * radius
    nkeys = meta[0]
    nnodes = meta[1]
    for k in range(k0, n):
        if k < n - 1:
            ax, ay, az = pts[k, 0], pts[k, 1], pts[k, 2]
            bx, by, bz = pts[k + 1, 0], pts[k + 1, 1], pts[k + 1, 2]
            ta = t_s[k]
            tb = t_s[k + 1]
        else:
            ax, ay, az = pts[k, 0], pts[k, 1], pts[k, 2]
            bx, by, bz = ax, ay, az
            ta = t_s[k]
            tb = hold_end_s
            if not tb > ta:
                continue
        dx, dy, dz = bx - ax, by - ay, bz - az
        ll = dx * dx + dy * dy + dz * dz
        # voxel index range whose centres (o + (i + 0.5) cell) can be within radius
        i0 = max(0, int(math.ceil((min(ax, bx) - radius - ox) / cell - 0.5)))
        i1 = min(nx - 1, int(math.floor((max(ax, bx) + radius - ox) / cell - 0.5)))
        j0 = max(0, int(math.ceil((min(ay, by) - radius - oy) / cell - 0.5)))
        j1 = min(ny - 1, int(math.floor((max(ay, by) + radius - oy) / cell - 0.5)))
        l0 = max(0, int(math.ceil((min(az, bz) - radius - oz) / cell - 0.5)))
        l1 = min(nz - 1, int(math.floor((max(az, bz) + radius - oz) / cell - 0.5)))
        nbox = max(0, i1 - i0 + 1) * max(0, j1 - j0 + 1) * max(0, l1 - l0 + 1)
        need = _tube_bound(ax, ay, az, bx, by, bz, radius, cell, nbox)
        if nnodes + need > lo_s.size or 2 * (nkeys + need) > keys.size:
            meta[0] = nkeys
            meta[1] = nnodes
            return k, need
        # row by row: only the x-range of a row that can reach the segment is scanned. The
        # whole index box of a long diagonal chord grows with the cube of its length (an RRT*
        # chord from the grid origin across a large city: 10^8 centres, seconds a leg), the
        # rows only with its square and the scanned voxels with its tube
        slack = 1e-9 * cell
        for z in range(l0, l1 + 1):
            cz = oz + (z + 0.5) * cell
            zlo, zhi = _axis_range(az, dz, cz, radius + slack, 0.0, 1.0)
            if zlo > zhi:
                continue
            for y in range(j0, j1 + 1):
                cy = oy + (y + 0.5) * cell
                # the part of the segment within the radius of the row in y and in z
                slo, shi = _axis_range(ay, dy, cy, radius + slack, zlo, zhi)
                if slo > shi:
                    continue
                xa, xb = ax + slo * dx, ax + shi * dx
                x0 = max(i0, int(math.ceil((min(xa, xb) - radius - slack - ox) / cell - 0.5)))
                x1 = min(i1, int(math.floor((max(xa, xb) + radius + slack - ox) / cell - 0.5)))
                for x in range(x0, x1 + 1):
                    cx = ox + (x + 0.5) * cell
                    # distance from the centre to the segment
                    s = 0.0
                    if ll > 0.0:
                        s = ((cx - ax) * dx + (cy - ay) * dy + (cz - az) * dz) / ll
                        s = min(1.0, max(0.0, s))
                    ex = ax + s * dx - cx
                    ey = ay + s * dy - cy
                    ez = az + s * dz - cz
                    if ex * ex + ey * ey + ez * ez > r2:
                        continue
                    wa, wb = _ball_window(ax, ay, az, dx, dy, dz, ll, cx, cy, cz, r2, ta, tb)
                    key = (x + 1) + px * ((y + 1) + py * (z + 1))
                    h = _hash_slot(keys, key, shift)
                    if keys[h] == -1:
                        keys[h] = key
                        heads[h] = -1
                        nkeys += 1
                    node = heads[h]
                    # a tube is inserted in time order: its previous interval on
                    # this voxel is the list head, so merging needs no search
                    if node >= 0 and own[node] == owner and wa <= hi_s[node] and wb >= lo_s[node]:
                        lo_s[node] = min(lo_s[node], wa)
                        hi_s[node] = max(hi_s[node], wb)
                    else:
                        lo_s[nnodes] = wa
                        hi_s[nnodes] = wb
                        own[nnodes] = owner
                        nxt[nnodes] = node
                        heads[h] = nnodes
                        nnodes += 1
    meta[0] = nkeys
    meta[1] = nnodes
    return n, 0


@njit
def _first_conflict_kernel(keys, heads, nxt, lo_s, hi_s, own, shift, vox, t_s, cptr, cvox, k0, k1, ign_lo,
                           ign_hi, px, py, min_end_frac):
    """First segment ``k`` in ``[k0, k1)`` of a timed voxel sequence that conflicts.

    Segment ``k`` joins ``(vox[k], t_s[k])`` and ``(vox[k + 1], t_s[k + 1])`` (padded
    indices on a grid of ``px`` x ``py`` padded rows; equal voxels = hovering); the
    further voxels of its cover are ``cvox[cptr[k]:cptr[k + 1]]``. Each voxel is checked
    during its window (:func:`_cover_window`; the ends' windows at least
    ``min_end_frac`` of the span). Owners in ``[ign_lo, ign_hi]`` are ignored.

    Returns
    -------
    k, owner, lo, hi, clear
        ``k = -1`` when there is no conflict; otherwise the owner of the first
        overlapping interval found, the earliest ``lo`` / latest ``hi`` over all
        intervals that overlap the segment on its voxels, and ``clear``: the delay of
        the segment after which every one of them ends by its voxel's window start.
    """
    pxy = px * py
    for k in range(k0, k1):
        ta = t_s[k]
        tb = t_s[k + 1]
        a = vox[k]
        b = vox[k + 1]
        ax, ay, az = a % px, (a // px) % py, a // pxy
        dx, dy, dz = b % px - ax, (b // px) % py - ay, b // pxy - az
        ll = float(dx * dx + dy * dy + dz * dz)
        found = False
        first_owner = -1
        lo_min = np.inf
        hi_max = -np.inf
        clear = 0.0
        ne = 2 + cptr[k + 1] - cptr[k]
        for e in range(ne):
            if e < 2:
                v = vox[k + e]
                if e == 1 and v == a:
                    continue
            else:
                v = cvox[cptr[k] + e - 2]
            w0, w1 = _cover_window(e, v % px - ax, (v // px) % py - ay, v // pxy - az, dx, dy, dz, ll, ta, tb,
                                   min_end_frac)
            h = _hash_slot(keys, v, shift)
            if keys[h] == -1:
                continue
            node = heads[h]
            while node >= 0:
                o = own[node]
                if (o < ign_lo or o > ign_hi) and lo_s[node] < w1 and w0 < hi_s[node]:
                    if not found:
                        first_owner = o
                    found = True
                    lo_min = min(lo_min, lo_s[node])
                    hi_max = max(hi_max, hi_s[node])
                    clear = max(clear, hi_s[node] - w0)
                node = nxt[node]
        if found:
            return k, first_owner, lo_min, hi_max, clear
    return -1, -1, 0.0, 0.0, 0.0


@njit(inline="always")
def _cover_window(e, cx, cy, cz, dx, dy, dz, ll, ta, tb, min_end_frac):
    """The window ``[w0, w1]`` in which a segment ``0 -> d`` (cells, flown ``ta -> tb``) is within
    ``sqrt(3)/2`` cells of its cover voxel ``c`` (offset from the start; ``e`` 0: the start,
    1: the end, else a further voxel): the chord of the segment in that ball, mapped to time
    (the module docstring). The ends' windows are at least ``min_end_frac`` of the span; a
    hover (``ll = 0``) or an unbounded span (a hold) is checked whole."""
    if ll == 0.0 or not (tb < np.inf):
        return ta, tb
    span = tb - ta
    if e < 2:
        r = max(math.sqrt(0.75 / ll), min_end_frac)
        if r >= 1.0:
            return ta, tb
        if e == 0:
            return ta, ta + r * span
        return tb - r * span, tb
    # a further voxel: the segment's chord in its ball, as a reserving flight's window (the
    # covers are chosen among the voxels whose ball the segment meets, so the chord exists)
    return _ball_window(0.0, 0.0, 0.0, float(dx), float(dy), float(dz), ll, float(cx), float(cy), float(cz), 0.75,
                        ta, tb)


@dataclass(frozen=True)
class Conflict:
    """The first conflicting segment of a timed path.

    ``segment`` indexes the timed sequence passed to
    :meth:`Reservations.first_conflict`; ``lo_s`` / ``hi_s`` span every reserved
    interval that overlaps it (on its voxels, during their windows).
    """

    segment: int
    owner: int
    lo_s: float
    hi_s: float
    #: delay of the segment after which each of those intervals ends by the start of its
    #: voxel's window (module docstring): at least what a hover-wait before it must add
    clear_s: float = 0.0


class Reservations:
    """Space-time reservation table of one grid (see the module docstring).

    Parameters
    ----------
    grid : VoxelGrid
    radius_m : float
        Reservation radius around each flight; at least
        :func:`required_radius_m` for the conflict rule to guarantee D_min.
    capacity : int
        Initial number of hash slots and nodes (both grow on demand).
    """

    def __init__(self, grid: VoxelGrid, radius_m: float, capacity: int = 1 << 12):
        if not (math.isfinite(radius_m) and radius_m > 0):
            raise ValueError(f"reservations.radius_m must be > 0; got {radius_m!r}")
        self.grid = grid
        self.radius_m = float(radius_m)
        cap = 1 << max(4, int(capacity - 1).bit_length())
        self.keys = np.full(cap, -1, np.int64)
        self.heads = np.full(cap, -1, np.int64)
        self.nxt = np.empty(cap, np.int64)
        self.lo_s = np.empty(cap, np.float64)
        self.hi_s = np.empty(cap, np.float64)
        self.owner = np.empty(cap, np.int64)
        self.meta = np.zeros(2, np.int64)
        self._next_owner = 0
        #: label of each owner id (e.g. ``"fire 3 uav 1"``)
        self.labels: dict[int, str] = {}

    # -- bookkeeping -------------------------------------------------------------
    def restore(self, snapshot: "Reservations") -> None:
        """Make this table (in place: callers hold it) equal to an earlier :meth:`copy`."""
        self.__dict__.update(snapshot.copy().__dict__)

    @property
    def shift(self) -> int:
        return 64 - (self.keys.size.bit_length() - 1)

    @property
    def n_voxels(self) -> int:
        """Voxels holding at least one interval."""
        return int(self.meta[0])

    @property
    def n_intervals(self) -> int:
        return int(self.meta[1])

    def new_owner(self, label: str = "") -> int:
        """A fresh owner id for one flight."""
        o = self._next_owner
        self._next_owner += 1
        self.labels[o] = label
        return o

    def copy(self) -> "Reservations":
        other = Reservations.__new__(Reservations)
        other.__dict__.update({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()
                               if k not in _NODE_ARRAYS})
        n = int(self.meta[1])
        for name in _NODE_ARRAYS:  # the pool beyond the used nodes is never read: not copied
            a = getattr(self, name)
            b = np.empty_like(a)
            b[:n] = a[:n]
            setattr(other, name, b)
        other.labels = dict(self.labels)
        return other

    def forget_before(self, t_s: float) -> int:
        """Drop every interval that ends by ``t_s``; returns how many were dropped.

        A query of a segment starting at ``t_a >= t_s`` conflicts only with intervals
        ``hi > t_a``, so those that end by ``t_s`` can never matter again once every
        later query starts at ``t_s`` or after -- as in a run, whose missions are planned
        in fire-time order (:func:`uavfire.experiment.run_rows`). Without it the table
        keeps every flight of the whole period, and each snapshot (:meth:`copy`) copies
        them all. The table is compacted only when at least half of its intervals are
        dead (amortised linear); each voxel's intervals keep their order.
        """
        n = int(self.meta[1])
        if n < 1024:
            return 0
        live_keys, live = _count_live_kernel(self.keys, self.heads, self.nxt, self.hi_s, float(t_s))
        if 2 * live > n:
            return 0
        kcap = 1 << max(12, int(2 * live_keys * 2 - 1).bit_length())
        ncap = 1 << max(12, int(live * 2 - 1).bit_length())
        keys = np.full(kcap, -1, np.int64)
        heads = np.full(kcap, -1, np.int64)
        arrs = {name: np.empty(ncap, getattr(self, name).dtype) for name in ("nxt", "lo_s", "hi_s", "owner")}
        nk, nn = _compact_kernel(self.keys, self.heads, self.nxt, self.lo_s, self.hi_s, self.owner, float(t_s), keys,
                                 heads, arrs["nxt"], arrs["lo_s"], arrs["hi_s"], arrs["owner"],
                                 64 - (kcap.bit_length() - 1))
        self.keys, self.heads = keys, heads
        for name, a in arrs.items():
            setattr(self, name, a)
        self.meta[0], self.meta[1] = nk, nn
        return n - nn

    def _reserve(self, extra_keys: int, extra_nodes: int) -> None:
        need_nodes = int(self.meta[1]) + extra_nodes
        if need_nodes > self.lo_s.size:
            cap = 1 << int(need_nodes * 2 - 1).bit_length()
            used = int(self.meta[1])
            for name in _NODE_ARRAYS:
                old = getattr(self, name)
                new = np.empty(cap, old.dtype)
                new[:used] = old[:used]  # the pool beyond the used nodes is never read (nor touched: no RSS)
                setattr(self, name, new)
        # keep the hash at most half full so probes stay short
        need_keys = 2 * (int(self.meta[0]) + extra_keys)
        if need_keys > self.keys.size:
            cap = 1 << int(need_keys - 1).bit_length()
            keys = np.full(cap, -1, np.int64)
            heads = np.full(cap, -1, np.int64)
            _rehash_kernel(self.keys, self.heads, keys, heads, 64 - (cap.bit_length() - 1))
            self.keys, self.heads = keys, heads

    # -- insert / query ------------------------------------------------------------
    def insert(self, points_m, times_s, owner: int, hold_end_s: float = np.inf) -> None:
        """Reserve the tube of a timed polyline (world metres, seconds).

        The last point is held until ``hold_end_s`` (default: for ever, the UAV
        stays on station at the fire).
        """
        pts = np.ascontiguousarray(points_m, dtype=np.float64).reshape(-1, 3)
        t = np.ascontiguousarray(times_s, dtype=np.float64).reshape(-1)
        if len(pts) != len(t) or len(pts) == 0:
            raise ValueError(f"points_m ({len(pts)}) and times_s ({len(t)}) must be non-empty and of equal length")
        if np.any(np.diff(t) < 0):
            raise ValueError("times_s must be non-decreasing")
        g = self.grid
        ox, oy, oz = g.origin_m
        k = 0
        while True:  # the kernel stops before a segment that might not fit; grow and go on from it
            k, need = _insert_kernel(self.keys, self.heads, self.nxt, self.lo_s, self.hi_s, self.owner, self.meta,
                                     self.shift, pts, t, float(hold_end_s), int(owner), self.radius_m,
                                     float(g.cell_m), ox, oy, oz, g.nx, g.ny, g.nz, k)
            if k >= len(pts):
                return
            self._reserve(int(need), int(need))

    def first_conflict(self, vox_padded, times_s, k0: int = 0, k1: int | None = None,
                       ignore: tuple = (-1, -1), sampled: bool = False) -> Conflict | None:
        """First conflicting segment of a timed sequence of padded voxel indices.

        Each segment is checked on its cover, each voxel during its window (module
        docstring), so a lattice move or chord spanning several cells is checked
        along its whole length, and each part only while it is flown.

        Parameters
        ----------
        vox_padded : array of int64, shape (m,)
        times_s : array of float64, shape (m,)
            Time at each entry; the sequence may end with ``inf`` (hold).
        k0, k1 : int
            Segments ``k0 <= k < k1`` are checked (default: all ``m - 1``).
        ignore : (int, int)
            Inclusive range of owner ids to ignore (the flight's own, or a fleet's).
        sampled : bool
            The voxels are those of points that are not voxel centres (a smoothed
            curve's samples, :meth:`padded_of_points`): each end's window then covers
            at least half its segment, which the radius slack of such points needs
            (module docstring).
        """
        v = np.ascontiguousarray(vox_padded, dtype=np.int64)
        t = np.ascontiguousarray(times_s, dtype=np.float64)
        if k1 is None:
            k1 = len(v) - 1
        cptr, cvox = self.covers(v)
        g = self.grid
        k, o, lo, hi, clear = _first_conflict_kernel(self.keys, self.heads, self.nxt, self.lo_s, self.hi_s,
                                                     self.owner, self.shift, v, t, cptr, cvox, int(k0), int(k1),
                                                     int(ignore[0]), int(ignore[1]), int(g.nx) + 2, int(g.ny) + 2,
                                                     0.5 if sampled else 0.0)
        if k < 0:
            return None
        return Conflict(int(k), int(o), float(lo), float(hi), float(clear))

    def covers(self, vox_padded) -> tuple[np.ndarray, np.ndarray]:
        """The cover voxels of each segment beyond its ends, as ``(ptr, padded voxels)``.

        Segment ``k`` of the sequence owns ``vox[ptr[k]:ptr[k + 1]]``; ``ptr`` has one
        entry per point (the last closes the last segment).
        """
        v = np.ascontiguousarray(vox_padded, dtype=np.int64).reshape(-1)
        g = self.grid
        px, py = g.nx + 2, g.ny + 2
        tptr, tcells = cover_table()
        # chords beyond the table (RRT*'s, APF's, smoothed ones) from segment_cover's cache:
        # a flight's path is checked again after every wait or shift, the geometry unchanged
        far = _far_offsets(v, px, py)
        if far.shape[0] == 0:
            return _covers_kernel(v, px, py, tptr, tcells, _NO_PTR, _NO_CELLS)
        cs = [segment_cover(d) for d in map(tuple, far.tolist())]
        fptr = np.zeros(len(cs) + 1, np.int64)
        fptr[1:] = np.cumsum([len(c) for c in cs])
        return _covers_kernel(v, px, py, tptr, tcells, fptr, np.ascontiguousarray(np.vstack(cs), dtype=np.int64))

    def intervals(self, voxel) -> list[tuple[float, float, int]]:
        """``(lo_s, hi_s, owner)`` reserved at an (unpadded) voxel, oldest first (plain Python)."""
        key = _padded_index(self.grid, np.asarray(voxel, dtype=np.int64).reshape(1, 3))[0]
        mask = self.keys.size - 1
        h = ((int(key) * int(_HASH_MUL)) & 0xFFFFFFFFFFFFFFFF) >> self.shift
        while self.keys[h] != -1 and self.keys[h] != key:
            h = (h + 1) & mask
        out = []
        if self.keys[h] == key:
            node = int(self.heads[h])
            while node >= 0:
                out.append((float(self.lo_s[node]), float(self.hi_s[node]), int(self.owner[node])))
                node = int(self.nxt[node])
        return out[::-1]

    def padded_of_points(self, points_m) -> np.ndarray:
        """Padded flat index of the voxel containing each world point (for :meth:`first_conflict`)."""
        g = self.grid
        v = g.world_to_voxel(np.asarray(points_m, dtype=np.float64).reshape(-1, 3))
        v = np.clip(v, -1, np.array([g.nx, g.ny, g.nz]))
        return _padded_index(g, v)


@lru_cache(maxsize=65536)
def segment_cover(d: tuple) -> np.ndarray:
    """Fewest voxel offsets that, with the two ends, cover the segment ``0 -> d`` (module docstring).

    Parameters
    ----------
    d : tuple of 3 int
        The segment between two voxel centres (cells).

    Returns
    -------
    ndarray of int64, shape (k, 3)
        Offsets from the segment's start, the ends excluded, sorted; every point of
        the segment is within ``sqrt(3)/2`` cells of the centre of an end or of one
        of them. Empty for unit moves (each point is within half their length of an end).

    Notes
    -----
    The points of the segment ``s d`` within ``rho`` of a centre ``c`` are one
    parameter interval (a line meets a ball in a chord); a greedy sweep over those
    intervals gives a smallest cover of ``[0, 1]`` (:func:`_cover_kernel`).
    Candidates lie in the segment's bounding box, so a cover voxel is inside the
    grid whenever both ends are. Cached: lattice moves repeat, and an RRT* or
    smoothed path's long chords are looked up again by every conflict check.
    """
    out = _cover_kernel(int(d[0]), int(d[1]), int(d[2]))
    out.flags.writeable = False  # shared by the cache
    return out


@njit
def _cover_kernel(dx, dy, dz):
    """:func:`segment_cover` of ``(dx, dy, dz)``, in linear time in the segment's length.

    Candidates: a centre ``c`` within ``rho = sqrt(3)/2`` of a point ``p = s d`` is
    within 1 cell, per axis, of the voxel nearest a sample ``s = k / (2 L)``
    (``L = max |d_i|``): ``|c_i - p_i| <= rho``, ``|p_i - p'_i| <= 1/4`` for the
    nearest sample ``p'`` and ``|p'_i - round(p'_i)| <= 1/2``, so the integer
    ``|c_i - round(p'_i)| <= 1.62`` is at most 1. They are deduplicated and sorted
    (x, then y, then z), and the greedy takes, among the candidates whose interval
    starts by the covered prefix, the first one reaching farthest -- the order and
    rule of an exhaustive scan of the bounding box, so the cover is the same.
    """
    ll = float(dx * dx + dy * dy + dz * dz)
    if ll == 0.0:
        return np.zeros((0, 3), np.int64)
    rho2 = 0.75  # (sqrt(3)/2)^2: a voxel corner is exactly that far from the centres around it
    lx, hx = min(dx, 0), max(dx, 0)
    ly, hy = min(dy, 0), max(dy, 0)
    lz, hz = min(dz, 0), max(dz, 0)
    big = max(abs(dx), abs(dy), abs(dz))
    ns = 2 * big
    # candidate keys in the bounding box, as one integer (lexicographic order = key order)
    wy, wz = hy - ly + 1, hz - lz + 1
    keys = np.empty(27 * (ns + 1), np.int64)
    nk = 0
    for k in range(ns + 1):
        f = k / ns
        rx, ry, rz = int(np.floor(f * dx + 0.5)), int(np.floor(f * dy + 0.5)), int(np.floor(f * dz + 0.5))
        for ox in range(-1, 2):
            cx = rx + ox
            if cx < lx or cx > hx:
                continue
            for oy in range(-1, 2):
                cy = ry + oy
                if cy < ly or cy > hy:
                    continue
                for oz in range(-1, 2):
                    cz = rz + oz
                    if cz < lz or cz > hz:
                        continue
                    keys[nk] = ((cx - lx) * wy + (cy - ly)) * wz + (cz - lz)
                    nk += 1
    keys = np.unique(keys[:nk])  # sorted
    n = keys.size
    cs = np.empty((n, 3), np.int64)
    s0 = np.empty(n)
    s1 = np.empty(n)
    m = 0
    for i in range(n):
        key = keys[i]
        cz = key % wz + lz
        cy = (key // wz) % wy + ly
        cx = key // (wz * wy) + lx
        # |s d - c|^2 <= rho^2  <=>  ll s^2 - 2 (d.c) s + |c|^2 - rho^2 <= 0
        b = float(dx * cx + dy * cy + dz * cz)
        disc = b * b - ll * (float(cx * cx + cy * cy + cz * cz) - rho2)
        if disc < 0:
            continue
        r = math.sqrt(disc)
        a0, a1 = max(0.0, (b - r) / ll), min(1.0, (b + r) / ll)
        if a0 <= a1 and not (cx == 0 and cy == 0 and cz == 0) and not (cx == dx and cy == dy and cz == dz):
            cs[m, 0], cs[m, 1], cs[m, 2] = cx, cy, cz
            s0[m], s1[m] = a0, a1
            m += 1
    reach = math.sqrt(rho2 / ll)
    cur, goal = reach, 1.0 - reach  # covered by the start up to cur; the end covers from goal on
    used = np.zeros(m, np.bool_)
    pick = np.empty(m, np.int64)
    np_ = 0
    while cur < goal:
        best = -1
        for i in range(m):
            if not used[i] and s0[i] <= cur and (best < 0 or s1[i] > s1[best]):
                best = i
        if best < 0 or s1[best] <= cur:
            raise AssertionError("segment cannot be covered")  # cannot happen: voxels tile space
        used[best] = True
        pick[np_] = best
        np_ += 1
        cur = s1[best]
    out = cs[np.sort(pick[:np_])]  # candidate order is lexicographic: sorted offsets
    return out


#: offsets with every ``|d_i| <= COVER_TABLE_R`` have their cover looked up, not computed: lattice
#: moves reach at most 2 cells (conf/ motion reach) and repeat at every segment of every check
COVER_TABLE_R = 4
_COVER_TABLE: tuple | None = None


def cover_table() -> tuple[np.ndarray, np.ndarray]:
    """The covers (:func:`_cover_kernel`) of every offset within ``COVER_TABLE_R`` cells per
    axis, as ``(ptr, cells)``: offset ``d``'s key is ``((dx + R) w + dy + R) w + dz + R``
    (``w = 2 R + 1``) and its cover ``cells[ptr[key]:ptr[key + 1]]`` (k, 3). Built once a
    process (729 offsets, a few ms)."""
    global _COVER_TABLE
    if _COVER_TABLE is None:
        r = COVER_TABLE_R
        rng = range(-r, r + 1)
        covers = [_cover_kernel(dx, dy, dz) for dx in rng for dy in rng for dz in rng]
        ptr = np.zeros(len(covers) + 1, np.int64)
        ptr[1:] = np.cumsum([len(c) for c in covers])
        cells = np.vstack(covers).astype(np.int64) if ptr[-1] else np.zeros((0, 3), np.int64)
        _COVER_TABLE = (ptr, np.ascontiguousarray(cells))
    return _COVER_TABLE


_NO_PTR = np.zeros(1, np.int64)
_NO_CELLS = np.zeros((0, 3), np.int64)


@njit
def _far_offsets(v, px, py):
    """The offsets ``(k, 3)`` of the segments of padded voxels ``v`` (padded grid ``px`` x
    ``py``) beyond ``COVER_TABLE_R`` cells in some axis, in segment order."""
    n = v.shape[0]
    r = COVER_TABLE_R
    out = np.empty((max(n - 1, 0), 3), np.int64)
    k = 0
    for i in range(n - 1):
        a, b = v[i], v[i + 1]
        dx = b % px - a % px
        dy = (b // px) % py - (a // px) % py
        dz = b // (px * py) - a // (px * py)
        if abs(dx) > r or abs(dy) > r or abs(dz) > r:
            out[k, 0], out[k, 1], out[k, 2] = dx, dy, dz
            k += 1
    return out[:k]


@njit
def _covers_kernel(v, px, py, tptr, tcells, fptr, fcells):
    """:meth:`Reservations.covers` of padded voxels ``v`` on a padded grid ``px`` x ``py``
    wide: each segment longer than one cell in some axis gets :func:`_cover_kernel`'s voxels,
    looked up in :func:`cover_table` for offsets within ``COVER_TABLE_R`` cells per axis and
    taken, in segment order, from ``fcells[fptr[j]:fptr[j + 1]]`` for the ``j``-th segment
    beyond it (:func:`_far_offsets`, covered by the caller). Two passes (count, then fill),
    so the output is allocated once."""
    n = v.shape[0]
    ptr = np.zeros(n, np.int64)
    if n < 2:
        return ptr, np.zeros(0, np.int64)
    r = COVER_TABLE_R
    w = 2 * r + 1
    xs = np.empty(n, np.int64)
    ys = np.empty(n, np.int64)
    zs = np.empty(n, np.int64)
    for i in range(n):
        q = v[i] // px
        xs[i], ys[i], zs[i] = v[i] % px, q % py, q // py
    # each segment's cover as a range of one of the two tables: far[k] says which
    lo = np.empty(n - 1, np.int64)
    far = np.zeros(n - 1, np.bool_)
    j = 0
    for k in range(n - 1):
        dx, dy, dz = xs[k + 1] - xs[k], ys[k + 1] - ys[k], zs[k + 1] - zs[k]
        c = 0
        if abs(dx) <= r and abs(dy) <= r and abs(dz) <= r:
            if max(abs(dx), abs(dy), abs(dz)) > 1:
                key = ((dx + r) * w + dy + r) * w + dz + r
                lo[k] = tptr[key]
                c = tptr[key + 1] - tptr[key]
        else:
            far[k] = True
            lo[k] = fptr[j]
            c = fptr[j + 1] - fptr[j]
            j += 1
        ptr[k + 1] = ptr[k] + c
    out = np.empty(ptr[n - 1], np.int64)
    for k in range(n - 1):
        for q in range(ptr[k + 1] - ptr[k]):
            if far[k]:
                cx, cy, cz = fcells[lo[k] + q, 0], fcells[lo[k] + q, 1], fcells[lo[k] + q, 2]
            else:
                cx, cy, cz = tcells[lo[k] + q, 0], tcells[lo[k] + q, 1], tcells[lo[k] + q, 2]
            out[ptr[k] + q] = (xs[k] + cx) + px * ((ys[k] + cy) + py * (zs[k] + cz))
    return ptr, out


def _padded_index(grid: VoxelGrid, vox: np.ndarray) -> np.ndarray:
    """Padded flat indices of ``(n, 3)`` voxels (as :meth:`PaddedGrid.index`, without building it)."""
    v = np.asarray(vox, dtype=np.int64).reshape(-1, 3)
    px, py = grid.nx + 2, grid.ny + 2
    return (v[:, 0] + 1) + px * ((v[:, 1] + 1) + py * (v[:, 2] + 1))
