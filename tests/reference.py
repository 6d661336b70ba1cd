"""Slow, obvious references: the grid's rules and the shortest-path oracles.

Where the references live (one layout, one file per concern):

- ``reference.py`` (this file): the grid's rules and the generic oracles every
  other reference builds on -- the move set and *the* allowed-move rule (no corner
  cutting, written once), the segment sweep, path checks, D_min inflation, and
  shortest paths by heapq Dijkstra and by scipy's csgraph Dijkstra.
- ``naive_planners.py``: what is specific to one planner (improved A*'s eq. 16
  search, APF's distance field) and the random test cities.
- ``naive_fleet.py``: the fleet references (reservations, first conflict,
  continuous-time separation, the separation checker's numpy formulation, SIPP's
  minimum flight time).
- ``naive_motion.py``: the motion model's (pitch-limited move sets, the voxels a
  move sweeps).
- ``naive_flight.py``: the flown-path quantities in their numpy forms (eq. 8-9 segment
  times, eq. 14 turns, the densified and the resampled polyline), which the kernels of
  ``uav``, ``validity``, ``mission`` and ``smoothing`` must match to the bit.

Nothing here imports a kernel or ``uavfire``'s move tables or validity code: the
rules are written out again from the documentation (docs/planners.md, "Grid" in
docs/model.md) so that a bug in the package cannot hide in its own reference.

Every search takes the move set and the allowed-move rule as arguments
(``moves``, ``allowed(occ, v, m) -> bool``), defaulting to ``grid26`` with the
no-corner-cutting rule; a pitch-limited move set is another ``moves`` list with
:func:`sweep_free` as its rule. Edge costs are a function ``cost(v, m, g)`` of the
move ``m`` out of ``v`` reached at cost ``g`` (a schedule may depend on progress).
"""

from __future__ import annotations

import functools
import heapq
import itertools
import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

#: the 26 unit moves (dx, dy, dz) of ``grid26``
GRID26 = tuple(m for m in itertools.product((-1, 0, 1), repeat=3) if m != (0, 0, 0))


def is_free(occ, v) -> bool:
    """Whether voxel ``v = (x, y, z)`` lies in the grid and is free (occupancy 0)."""
    nz, ny, nx = occ.shape
    x, y, z = v
    return 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and occ[z, y, x] == 0


def box_free(occ, v, m) -> bool:
    """The ``grid26`` rule (no corner cutting): every voxel of the box spanned by the
    unit move ``m`` from ``v`` is in the grid and free (the source is not checked)."""
    for e in itertools.product(*({0, c} for c in m)):
        if e != (0, 0, 0) and not is_free(occ, (v[0] + e[0], v[1] + e[1], v[2] + e[2])):
            return False
    return True


def sweep_free(occ, v, m) -> bool:
    """The move rule for moves of any length: no voxel the segment between the two voxel
    centres touches (:func:`swept_offsets`) is blocked or outside the grid.

    On unit moves it is the same as :func:`box_free` (a diagonal passes through the
    shared edge or corner of its box, so it touches every voxel of that box).
    """
    return all(is_free(occ, (v[0] + e[0], v[1] + e[1], v[2] + e[2])) for e in swept_offsets(tuple(m)))


@functools.lru_cache(maxsize=None)
def swept_offsets(m) -> frozenset:
    """Offsets of the voxels whose closed box the centre-to-centre segment of move ``m``
    touches (the source excluded): the slab test of :func:`segment_touches_box` on every
    voxel of the move's bounding box widened by one."""
    a = (0.5, 0.5, 0.5)
    b = (0.5 + m[0], 0.5 + m[1], 0.5 + m[2])
    rng = [range(min(0, c) - 1, max(0, c) + 2) for c in m]
    return frozenset(e for e in itertools.product(*rng) if e != (0, 0, 0) and segment_touches_box(a, b, e))


def box_offsets(m) -> tuple:
    """Offsets of the voxels :func:`box_free` checks for the unit move ``m`` (its box, the source excluded)."""
    return tuple(e for e in itertools.product(*((0, c) if c else (0,) for c in m)) if e != (0, 0, 0))


def free_mask(occ, offsets):
    """For every voxel ``v``, whether ``v + e`` lies in the grid and is free for every offset
    ``e``: :func:`box_free` or :func:`sweep_free` for all voxels at once (one shifted view
    of the occupancy per offset instead of one :func:`is_free` call per voxel and offset;
    ``test_motion.test_masks_are_the_move_rules_at_every_voxel`` compares them)."""
    nz, ny, nx = occ.shape
    p = 1 + max((abs(c) for e in offsets for c in e), default=0)  # outside the grid counts as blocked
    blocked = np.ones((nz + 2 * p, ny + 2 * p, nx + 2 * p), bool)
    blocked[p:p + nz, p:p + ny, p:p + nx] = occ != 0
    ok = np.ones(occ.shape, bool)
    for ex, ey, ez in offsets:
        ok &= ~blocked[p + ez:p + ez + nz, p + ey:p + ey + ny, p + ex:p + ex + nx]
    return ok


def rule_offsets(allowed, m):
    """The offsets rule ``allowed`` checks for move ``m``, when it is one of the two written-out
    rules (:func:`box_free`, :func:`sweep_free`); ``None`` for any other rule."""
    if allowed is box_free:
        return box_offsets(tuple(m))
    if allowed is sweep_free:
        return tuple(swept_offsets(tuple(int(c) for c in m)))
    return None


def length_cells(v, m, g=0.0) -> float:
    """Edge cost: the move's length in cells (eq. 6 over cell_m)."""
    return math.sqrt(m[0] ** 2 + m[1] ** 2 + m[2] ** 2)


def move_time_s(m, cell_m, cruise, ascent, descent) -> float:
    """Eq. 8-9 as a speed envelope: the horizontal part at cruise or the height change at the
    ascent (z increases) or descent rate, whichever takes longer."""
    h = cell_m * math.hypot(m[0], m[1]) / cruise
    v = cell_m * m[2] / ascent if m[2] > 0 else -cell_m * m[2] / descent
    return max(h, v)


def legal_moves(occ, v, moves=GRID26, allowed=box_free, masks=None):
    """Yield ``(target, move)`` of every allowed move from free voxel ``v`` (in the order of
    ``moves``); ``masks``: :func:`allowed_masks` of the same arguments, to read instead of
    calling ``allowed``."""
    for k, m in enumerate(moves):
        if allowed(occ, v, m) if masks is None else masks[k][v[2], v[1], v[0]]:
            yield (v[0] + m[0], v[1] + m[1], v[2] + m[2]), m


def allowed_masks(occ, moves, allowed):
    """``[free_mask]`` of each move for one of the two written-out rules, else ``None``."""
    offs = [rule_offsets(allowed, m) for m in moves]
    return None if any(o is None for o in offs) else [free_mask(occ, o) for o in offs]


def shortest_path(occ, start, goal, moves=GRID26, allowed=box_free, cost=length_cells):
    """Plain Dijkstra with heapq: ``(cost, path)`` from ``start`` to ``goal``, or ``(inf, None)``.

    ``cost(v, m, g)`` prices the move ``m`` out of ``v``, reached at cost ``g`` (>= 0).
    """
    start, goal = tuple(start), tuple(goal)
    if not (is_free(occ, start) and is_free(occ, goal)):
        return math.inf, None
    moves = list(moves)
    masks = allowed_masks(occ, moves, allowed)
    dist = {start: 0.0}
    parent = {start: None}
    heap = [(0.0, start)]
    done = set()
    while heap:
        d, v = heapq.heappop(heap)
        if v in done:
            continue
        done.add(v)
        if v == goal:
            path = [v]
            while parent[path[-1]] is not None:
                path.append(parent[path[-1]])
            return d, path[::-1]
        for w, m in legal_moves(occ, v, moves, allowed, masks):
            nd = d + cost(v, m, d)
            if nd < dist.get(w, math.inf):
                dist[w] = nd
                parent[w] = v
                heapq.heappush(heap, (nd, w))
    return math.inf, None


def dijkstra_python(occ, start, goal, moves=GRID26, allowed=box_free, cost=length_cells) -> float:
    """The shortest path's cost (cells by default) by heapq Dijkstra; inf if unreachable."""
    return shortest_path(occ, start, goal, moves, allowed, cost)[0]


def dijkstra_scipy(occ, start, goal, moves=GRID26, allowed=box_free, cost=length_cells) -> float:
    """The same cost by scipy's csgraph Dijkstra over the whole move graph (an
    independent oracle; small grids only; ``cost`` must not depend on ``g``)."""
    nz, ny, nx = occ.shape
    idx = lambda v: v[0] + nx * (v[1] + ny * v[2])  # noqa: E731
    rows, cols, w = [], [], []
    for z, y, x in zip(*np.nonzero(occ == 0)):
        v = (int(x), int(y), int(z))
        for t, m in legal_moves(occ, v, moves, allowed):
            rows.append(idx(v))
            cols.append(idx(t))
            w.append(cost(v, m, 0.0))
    n = nx * ny * nz
    g = coo_matrix((w, (rows, cols)), shape=(n, n)).tocsr()
    d = dijkstra(g, indices=idx(tuple(start)))
    return float(d[idx(tuple(goal))])


def path_is_legal(occ, path, moves=GRID26, allowed=box_free) -> bool:
    """Whether every voxel of ``path`` is free and each step is an allowed move."""
    path = [tuple(int(c) for c in p) for p in path]
    moveset = set(moves)
    for a, b in zip(path, path[1:]):
        m = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
        if m not in moveset or not allowed(occ, a, m):
            return False
    return len(path) > 0 and all(is_free(occ, p) for p in path)


def path_length_cells(path) -> float:
    p = np.asarray(path, dtype=float)
    return float(np.sqrt((np.diff(p, axis=0) ** 2).sum(axis=1)).sum())


def segment_touches_box(p0, p1, c, eps=1e-9) -> bool:
    """Whether segment ``p0 -> p1`` (cell units) meets the closed box ``[c, c + 1]`` (slab test)."""
    t0, t1 = 0.0, 1.0
    for k in range(3):
        d = p1[k] - p0[k]
        if d == 0:
            if not (c[k] - eps <= p0[k] <= c[k] + 1 + eps):
                return False
            continue
        ta = (c[k] - p0[k]) / d
        tb = (c[k] + 1 - p0[k]) / d
        ta, tb = min(ta, tb), max(ta, tb)
        t0, t1 = max(t0, ta), min(t1, tb)
    return t0 <= t1 + eps


def segment_blocked_ref(occ, p0, p1, eps=1e-9) -> bool:
    """Whether segment ``p0 -> p1`` (cell units) touches the closed box of a blocked voxel.

    Voxels outside the grid count as blocked. Slab test against every blocked box.
    """
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    lo = np.floor(np.minimum(p0, p1)).astype(int) - 1
    hi = np.floor(np.maximum(p0, p1)).astype(int) + 1
    for x in range(lo[0], hi[0] + 1):
        for y in range(lo[1], hi[1] + 1):
            for z in range(lo[2], hi[2] + 1):
                if not is_free(occ, (x, y, z)) and segment_touches_box(p0, p1, (x, y, z), eps):
                    return True
    return False


def inflate_reference(occ, cell_m, clearance_m):
    """Free voxels whose box is nearer than ``clearance_m`` to a building box become 2 (brute force)."""
    out = occ.copy()
    zz, yy, xx = np.nonzero(occ == 1)
    lo = np.stack([xx, yy, zz], 1) * cell_m
    for z, y, x in zip(*np.nonzero(occ == 0)):
        c_lo = np.array([x, y, z]) * cell_m
        gap = np.maximum(np.maximum(lo - (c_lo + cell_m), c_lo - (lo + cell_m)), 0.0)
        if len(lo) and np.sqrt((gap**2).sum(axis=1)).min() < clearance_m - 1e-9:
            out[z, y, x] = 2
    return out


class IndexedHeap8:
    """The split heap's order in plain Python: an 8-ary min-heap of ``(f, g, node)`` slots with
    decrease-key, ordered by ``f``, ties by the larger ``g``; a pop moves the last entry down
    along the least child (the first of equal ones); ``pos`` maps a node to its slot.

    Written slot for slot after the sift rules, not after the kernel: the exact lattice
    search must pop the same node at every step whatever the heap's memory layout."""

    def __init__(self):
        self.slots: list[tuple[float, float, int]] = []
        self.pos: dict[int, int] = {}

    @staticmethod
    def _before(a, b) -> bool:
        return a[0] < b[0] or (a[0] == b[0] and a[1] > b[1])

    def _put(self, i, entry):
        self.slots[i] = entry
        self.pos[entry[2]] = i

    def _sift_up(self, i, entry):
        while i > 0:
            p = (i - 1) // 8
            if not self._before(entry, self.slots[p]):
                break
            self._put(i, self.slots[p])
            i = p
        self._put(i, entry)

    def push(self, v, f, g):
        self.slots.append(None)
        self._sift_up(len(self.slots) - 1, (f, g, v))

    def decrease(self, v, f, g):
        self._sift_up(self.pos[v], (f, g, v))

    def update(self, v, f, g):
        """A new key for ``v``, before or after its old one: up, or down along the least children."""
        i = self.pos[v]
        if not self._before(self.slots[i], (f, g, v)):
            self._sift_up(i, (f, g, v))
        else:
            self._sift_down(i, (f, g, v))

    def _sift_down(self, i, entry):
        n = len(self.slots)
        while 8 * i + 1 < n:
            kids = range(8 * i + 1, min(8 * i + 9, n))
            c = kids[0]
            for j in kids[1:]:
                if self._before(self.slots[j], self.slots[c]):
                    c = j
            if not self._before(self.slots[c], entry):
                break
            self._put(i, self.slots[c])
            i = c
        self._put(i, entry)

    def g(self, v) -> float:
        return self.slots[self.pos[v]][1]

    def pop(self):
        top = self.slots[0]
        del self.pos[top[2]]
        last = self.slots.pop()
        if self.slots:
            self._sift_down(0, last)
        return top
