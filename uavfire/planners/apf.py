"""Artificial potential field (APF) on the voxel grid, with a basin-filling escape.

The potential of voxel ``v`` (metres of attraction) is

    U(v) = k_att d(v, goal) + 0.5 k_rep (1 / rho(v) - 1 / rho0)^2  [rho(v) < rho0]  + W(v, h),

with ``d`` the straight-line distance to the goal (m), ``rho`` the distance from the
voxel centre to the nearest blocked voxel centre (m; exact up to ``rho0``, computed
lazily per evaluated voxel and cached per grid, the grid's faces counting as blocked
so they repel too) and ``W`` the learned raise of the escape (below). A step moves to
the legal move with the lowest ``U``: a steepest-descent step of the discrete field.

**Limits by construction.** The moves are the problem's motion model
(:mod:`uavfire.motion`): on ``pitch_limited`` the generated moves whose pitch is
within eq. 13's limit, legal when the segment's supercover is free, vertical ones only
in the take-off column (up to ``Problem.takeoff_top_z``) and the goal's column. With a
motion model the walk also keeps the yaw limit (eq. 14, ``uav.max_yaw_deg``): its
state is ``(voxel, heading)``, the heading being the horizontal direction of the last
non-vertical move (none before the first; a vertical move keeps it, as
:func:`uavfire.validity.turns_deg` skips vertical segments), and a move is a candidate
only if the turn from the heading onto it is within the limit, measured by the
validator's own :func:`uavfire.validity.yaw_deg`. So every step of the walk, and of
the delivered path, is a legal move whose turn the checker accepts. Without a motion
model (``Problem.motion`` None, MovingAI maps) the 26 unit moves, no corner cutting
and no yaw limit (the state is the voxel).

**Local minimum**: when no candidate is lower than the current state, its raise
``W`` is set so that ``U = min U(candidate) + delta`` (``delta = raise_cells`` cells of
attraction) and the walk moves to that lowest candidate. Raised states act as
virtual obstacles and fill the basin until the walk spills out of it (the learning
rule of LRTA*, which reaches the goal in a finite graph whose states can all reach
it). Under a yaw limit some states cannot (a corridor too narrow to turn round in), so
**dead ends**: a state with no candidate left (boxed in, or every candidate dead) can
never reach the goal: it is marked dead (``W = inf``) and the walk steps back to the
last state it came through that is not known dead. **Traps**: states that reach only
each other (two states of a take-off column whose heading points into dead ends) have
candidates, so basin filling
would bounce between them for ever; after 32, 64, 128, ... escapes the walk searches
the states reachable from where it stands (breadth first, at most 8 per escape, 1,024
to 2^18) and, if the goal is not among them, marks them all dead. Both marks are proofs,
so a dead start proves the goal unreachable within the limits (status
``unreachable``). An oscillation is a
move into a state visited before; both counts are reported. The walk ends at the
goal, or when the iteration, escape or time budget is exhausted (status
``timeout``); a goal in another face-connected component is ``unreachable`` before
any step.

**Delivered path**: the walk with its loops cut out: first every loop that returns to
the same ``(voxel, heading)`` state (the junction then turns exactly as the walk
did), then every loop that returns to the same voxel with another heading where the
junction's turn keeps the limit. Each step of the result is a step of the walk.

**Memory**: nothing per voxel of the grid. The distance cache and the learned raises
(which double as the visited marks) live in open-addressing hash tables holding only
the voxels (states) a walk evaluated, a few thousand per query, so a 100-million-voxel
city costs APF kilobytes to megabytes, not the 8-12 bytes per voxel of dense arrays
(docs/planners.md "apf").
"""

from __future__ import annotations

import math
import time
import weakref

import numpy as np

from uavfire._numba import njit
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, VoxelGrid
from uavfire.planners.common import KernelCode, config_or_kwargs, converge_iteration
from uavfire.planners.lattice import LatticeTables
from uavfire.problem import PlanResult, Problem, Status, finish_path
from uavfire.validity import yaw_deg
from uavfire.planners.configs import APFConfig  # noqa: F401 - re-exported

#: the 26 unit moves as one-word masks and no vertical exemption (``problem.motion`` None)
_GRID26_REQ = np.ascontiguousarray(MOVE_REQUIRED.astype(np.uint64).reshape(-1, 1))
_GRID26_VERT = np.zeros(len(MOVE_CELLS), np.bool_)

#: Fibonacci hashing multiplier (2^64 / golden ratio)
_GOLD = np.uint64(0x9E3779B97F4A7C15)
#: the distance cache of one grid is emptied at the start of a query once it holds more
#: entries than this (about 50 MB of table at most)
DIST_CACHE_MAX_ENTRIES = 1 << 21
#: initial slots of a query's table of learned raises (it doubles when half full)
LEARNED_SLOTS = 1 << 12
#: initial length of a query's walk arrays (they double as the walk needs)
WALK_SLOTS = 1 << 12
#: escapes before the first trap check (:func:`_closure`); the next one at twice as many
TRAP_CHECK_ESCAPES = 32
#: largest trap a check can prove (states)
TRAP_MAX_STATES = 1 << 18


#: states a trap check may explore per escape so far (:func:`trap_cap`)
TRAP_STATES_PER_ESCAPE = 8


@njit
def _read_block(occ, u, block_off, nb, blocked):
    """Set bit ``b`` of ``blocked`` (uint64 words) for each non-free voxel ``u + block_off[b]``:
    the block around a state that every move's swept voxels are tested against."""
    for w in range(blocked.size):
        blocked[w] = 0
    one = np.uint64(1)
    for b in range(nb):
        if occ[u + block_off[b]] != 0:
            blocked[b >> 6] |= one << np.uint64(b & 63)


@njit
def trap_cap(esc, per_escape):
    """States a trap check explores after ``esc`` escapes: ``per_escape`` per escape (default
    :data:`TRAP_STATES_PER_ESCAPE`), 1,024 to :data:`TRAP_MAX_STATES`. With the checks at
    doubling escape counts, all of them together expand at most about ``2 per_escape``
    states per escape, and none runs before 32 escapes (a city leg rarely needs them).

    Measured (docs/planners.md "apf"): 8 per escape solves the hardest random 12 x 12 x 5
    city at a 30 deg yaw limit in 17,825 steps (2 or 4: 216,021, traps proven later) and
    the hardest small-city leg (8,138 steps, about 4,000 escapes) in 145-243 ms (16: 229-446).
    """
    return min(max(1024, per_escape * esc), TRAP_MAX_STATES)


# -- open-addressing hash tables (keys >= 0; -1 marks an empty slot) --------------------------


@njit
def _slot(keys, key):
    """The slot of ``key`` in ``keys`` (linear probing): where it is, or the empty slot where it goes.

    ``keys.shape[0]`` is a power of two and the table is never full (load <= 1/2).
    """
    mask = np.uint64(keys.shape[0] - 1)
    i = ((np.uint64(key) * _GOLD) >> np.uint64(32)) & mask
    while True:
        k = keys[np.int64(i)]
        if k == key or k < 0:
            return np.int64(i)
        i = (i + np.uint64(1)) & mask


@njit
def _rehash(keys, vals, new_keys, new_vals):
    for i in range(keys.shape[0]):
        k = keys[i]
        if k >= 0:
            s = _slot(new_keys, k)
            new_keys[s] = k
            new_vals[s] = vals[i]


@njit
def _put(keys, vals, count, key, val):
    s = _slot(keys, key)
    if keys[s] != key:
        keys[s] = key
        count[0] += 1
    vals[s] = val


@njit
def _get(keys, vals, key, default):
    s = _slot(keys, key)
    return vals[s] if keys[s] == key else default


class HashTable:
    """``int64 -> value`` open-addressing table the kernels read and write in place.

    Parameters
    ----------
    slots : int
        Initial slot count (rounded up to a power of two).
    dtype : numpy dtype
        Value type.

    Notes
    -----
    A kernel inserts only while the load stays at most 1/2 (it checks
    :attr:`count` against the slots before a step that may insert and hands control
    back when the table needs to grow); :meth:`reserve` doubles the table.
    """

    def __init__(self, slots: int, dtype):
        n = 1 << max(int(slots) - 1, 1).bit_length()
        self.keys = np.full(n, -1, np.int64)
        self.vals = np.zeros(n, dtype)
        self.count = np.zeros(1, np.int64)
        # compile (or load) the growth kernel for this value type now, not inside a timed query
        _rehash(self.keys[:0], self.vals[:0], self.keys[:0], self.vals[:0])

    def reserve(self, extra: int) -> None:
        """Grow (doubling) until ``extra`` more entries keep the load at most 1/2."""
        n = self.keys.shape[0]
        while 2 * (int(self.count[0]) + int(extra)) > n:
            n *= 2
        if n != self.keys.shape[0]:
            keys = np.full(n, -1, np.int64)
            vals = np.zeros(n, self.vals.dtype)
            _rehash(self.keys, self.vals, keys, vals)
            self.keys, self.vals = keys, vals

    def get(self, key: int, default=None):
        s = int(_slot(self.keys, np.int64(key)))
        return self.vals[s] if self.keys[s] == key else default

    def __len__(self) -> int:
        return int(self.count[0])

    @property
    def nbytes(self) -> int:
        return self.keys.nbytes + self.vals.nbytes


# -- truncated obstacle distance (the repulsion's rho) --------------------------------------


@njit
def _rho_scan(v, occ, px, py, pz, reach):
    """Distance (cells) from padded voxel ``v``'s centre to the nearest blocked voxel centre, capped.

    Returns ``min(true distance, reach + 1)``: a blocked centre outside the
    ``(2 reach + 1)^3`` box around ``v`` is at least ``reach + 1`` cells away, and
    ``reach + 1`` cells is beyond the repulsion's influence. Outside the padded
    array counts as blocked, as its border does.
    """
    x = v % px
    y = (v // px) % py
    z = v // (px * py)
    best2 = (reach + 1) * (reach + 1)
    for dz in range(-reach, reach + 1):
        for dy in range(-reach, reach + 1):
            for dx in range(-reach, reach + 1):
                r2 = dx * dx + dy * dy + dz * dz
                if r2 >= best2:
                    continue
                cx = x + dx
                cy = y + dy
                cz = z + dz
                if cx < 0 or cy < 0 or cz < 0 or cx >= px or cy >= py or cz >= pz:
                    best2 = r2
                elif occ[cx + px * (cy + py * cz)] != 0:
                    best2 = r2
    return np.float32(math.sqrt(best2))


@njit
def _rho_cells(v, occ, px, py, pz, reach, dkeys, dvals, dcount):
    """:func:`_rho_scan`, cached in the hash table ``dkeys``/``dvals`` (room for one insert assumed)."""
    s = _slot(dkeys, v)
    if dkeys[s] == v:
        return dvals[s]
    d = _rho_scan(v, occ, px, py, pz, reach)
    dkeys[s] = v
    dvals[s] = d
    dcount[0] += 1
    return d


@njit
def _rho_many(vox, occ, px, py, pz, reach, dkeys, dvals, dcount, out):
    for i in range(vox.shape[0]):
        out[i] = _rho_cells(vox[i], occ, px, py, pz, reach, dkeys, dvals, dcount)


@njit
def _fill_field(occ, px, py, pz, reach, dist):
    for v in range(occ.shape[0]):
        dist[v] = _rho_scan(v, occ, px, py, pz, reach)


def truncated_distance_cells(grid: VoxelGrid, reach: int) -> np.ndarray:
    """The whole truncated distance field (padded by 1, flat) at once: for tests and pictures."""
    pg = grid.padded
    dist = np.empty(pg.occ.size, dtype=np.float32)
    _fill_field(pg.occ, pg.px, pg.py, pg.pz, int(reach), dist)
    return dist


_FIELDS: "weakref.WeakKeyDictionary[VoxelGrid, dict]" = weakref.WeakKeyDictionary()


def distance_field_cells(grid: VoxelGrid, pad: int = 1, reach: int = 2) -> HashTable:
    """The lazily filled cache of the truncated obstacle distance (cells, float32), one per grid,
    border width ``pad`` (keys are ``grid.padded_by(pad)`` flat indices) and ``reach``.

    It starts empty; the kernel adds a voxel the first time a walk evaluates it
    (:func:`_rho_cells`), and entries stay valid for every later query on the same
    grid. A full Euclidean distance transform of a 100-million-voxel city took 30 s
    and a dense float32 cache 400 MB; a walk evaluates a few thousand voxels.
    """
    per = _FIELDS.setdefault(grid, {})
    key = (int(pad), int(reach))
    f = per.get(key)
    if f is None:
        f = per[key] = HashTable(1 << 14, np.float32)
    return f


def cached_distances_cells(grid: VoxelGrid, vox, pad: int = 1, reach: int = 2) -> np.ndarray:
    """:func:`_rho_cells` of unpadded voxels ``vox`` (n, 3) through the grid's cache (tests)."""
    pg = grid.padded_by(pad)
    idx = np.array([pg.index(v) for v in np.asarray(vox).reshape(-1, 3)], np.int64)
    f = distance_field_cells(grid, pad, reach)
    f.reserve(len(idx))
    out = np.empty(len(idx), np.float32)
    _rho_many(idx, pg.occ, pg.px, pg.py, pg.pz, int(reach), f.keys, f.vals, f.count, out)
    return out


# -- face-connected components, stored sparsely ---------------------------------------------


@njit
def _find(parent, i):
    """Root of ``i`` in a union-find forest (path halving); a root is its set's smallest index."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit
def _union(parent, a, b):
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra < rb:
        parent[rb] = ra
    elif rb < ra:
        parent[ra] = rb


@njit
def _row_runs(occ, nx, nrows, ptr, rs, re):
    """The free runs of every grid row (``nrows = ny * nz`` rows of ``nx`` voxels, flat
    order): row ``r`` owns runs ``ptr[r] .. ptr[r + 1] - 1``, run ``k`` covering
    ``x = rs[k] .. re[k] - 1``. With ``rs`` of size 0 only counts (fills ``ptr``)."""
    fill = rs.shape[0] > 0
    k = 0
    for r in range(nrows):
        ptr[r] = k
        o = r * nx
        x = 0
        while x < nx:
            while x < nx and occ[o + x] != 0:
                x += 1
            if x == nx:
                break
            x0 = x
            while x < nx and occ[o + x] == 0:
                x += 1
            if fill:
                rs[k] = x0
                re[k] = x
            k += 1
    ptr[nrows] = k
    return k


@njit
def _join_rows(parent, ptr, rs, re, ra, rb):
    """Union every run of row ``ra`` with the runs of row ``rb`` it overlaps in x (the rows
    are face neighbours: y or z apart by one); both rows' runs are sorted, so one merge."""
    i, i1 = ptr[ra], ptr[ra + 1]
    j, j1 = ptr[rb], ptr[rb + 1]
    while i < i1 and j < j1:
        if rs[i] < re[j] and rs[j] < re[i]:
            _union(parent, i, j)
        if re[i] < re[j]:  # the run that ends first cannot overlap anything further on
            i += 1
        else:
            j += 1


@njit
def _components_kernel(occ, nx, ny, nz):
    """Union-find over the free runs of the grid's rows (a run is joined to the runs it
    overlaps in the row below, y - 1, and in the layer below, z - 1: face connectivity);
    returns ``(flat indices of the free voxels outside the largest component, their
    components, largest id)``; a component's id is its root run."""
    nrows = ny * nz
    ptr = np.empty(nrows + 1, np.int64)
    none = np.empty(0, np.int32)
    n = _row_runs(occ, nx, nrows, ptr, none, none)
    rs = np.empty(max(n, 1), np.int32)
    re = np.empty(max(n, 1), np.int32)
    _row_runs(occ, nx, nrows, ptr, rs, re)
    parent = np.arange(max(n, 1))
    for z in range(nz):
        for y in range(ny):
            r = z * ny + y
            if y > 0:
                _join_rows(parent, ptr, rs, re, r, r - 1)
            if z > 0:
                _join_rows(parent, ptr, rs, re, r, r - ny)
    size = np.zeros(max(n, 1), np.int64)
    for k in range(n):
        size[_find(parent, k)] += re[k] - rs[k]
    main = np.int64(np.argmax(size)) if n else np.int64(-1)
    nfree = 0
    for k in range(n):
        nfree += re[k] - rs[k]
    rest = nfree - (size[main] if n else 0)
    idx = np.empty(rest, np.int64)
    comp = np.empty(rest, np.int64)
    j = 0
    for r in range(nrows):  # rows, and runs within a row, in flat order: idx comes out sorted
        for k in range(ptr[r], ptr[r + 1]):
            root = _find(parent, k)
            if root != main:
                for x in range(rs[k], re[k]):
                    idx[j] = r * nx + x
                    comp[j] = root
                    j += 1
    return idx, comp, main


class SparseComponents:
    """Face-connected components of a grid's free voxels, holding only the voxels outside
    the largest one.

    Two free voxels are joined by legal moves only if they are face-connected (every
    move's supercover is a face-connected chain of free voxels; for the 26 unit moves
    the no-corner-cutting box), so different components prove a goal unreachable for
    every motion model. :func:`uavfire.planners.common.free_components` keeps an int32
    label per voxel (400 MB on a 100-million-voxel city, plus its transient input);
    here the free voxels of each x row are cut into runs, a union-find joins each run
    to the runs it overlaps in the row at y - 1 and in the row at z - 1 (its sets are the
    3D components), and only the voxels not in the largest component (sealed courtyards
    and the like) are kept, as sorted flat indices with their component. A city's rows
    hold a few runs each (open air is one run a row), so this touches each voxel once,
    in the scan that finds the runs, and unions runs, not voxels: on the dual city 20x
    faster than labelling each layer voxel by voxel. The extra memory while building is
    24 bytes a run.
    """

    def __init__(self, grid: VoxelGrid):
        nz, ny, nx = grid.occ.shape
        self.idx, self.comp, main = _components_kernel(grid.occ.reshape(-1), nx, ny, nz)
        self.main = int(main)
        self.nx, self.ny = nx, ny

    def component(self, v) -> int:
        """Component of free voxel ``v = (x, y, z)``."""
        f = int(v[0]) + self.nx * (int(v[1]) + self.ny * int(v[2]))
        i = int(np.searchsorted(self.idx, f))
        return int(self.comp[i]) if i < len(self.idx) and self.idx[i] == f else self.main

    def connected(self, a, b) -> bool:
        """Whether free voxels ``a`` and ``b`` are face-connected."""
        return self.component(a) == self.component(b)

    @property
    def nbytes(self) -> int:
        return self.idx.nbytes + self.comp.nbytes


_COMPONENTS: "weakref.WeakKeyDictionary[VoxelGrid, SparseComponents]" = weakref.WeakKeyDictionary()


def sparse_components(grid: VoxelGrid) -> SparseComponents:
    """:class:`SparseComponents` of ``grid``, cached per grid."""
    c = _COMPONENTS.get(grid)
    if c is None:
        c = _COMPONENTS[grid] = SparseComponents(grid)
    return c


# -- headings and the yaw limit (eq. 14) ---------------------------------------------------


def heading_tables(moves: np.ndarray, max_yaw_deg: float | None):
    """Heading classes of a move set and which move may follow which heading.

    Parameters
    ----------
    moves : int array (m, 3)
    max_yaw_deg : float or None
        The yaw limit of eq. 14; None (or >= 180) for none.

    Returns
    -------
    hm : int64[m]
        Heading class of each move (its primitive horizontal direction), -1 for a pure
        vertical move (no heading: it keeps the one before).
    turn : bool[nh, m]
        ``turn[c, m]``: move ``m`` may follow heading ``c``, i.e. the turn between the
        two horizontal directions, as :func:`uavfire.validity.yaw_deg` measures it, is
        within the limit (with the tolerance of :func:`uavfire.metrics.yaw_violations`);
        row ``nh - 1`` is "no heading yet" and allows every move; a vertical move is
        always allowed.
    nh : int
        Number of heading states (classes + 1); 1 without a limit (the state is the voxel).
    """
    moves = np.asarray(moves, dtype=np.int64)
    n = len(moves)
    if max_yaw_deg is None or max_yaw_deg >= 180.0:
        return np.full(n, -1, np.int64), np.ones((1, n), np.bool_), 1
    dirs: dict = {}
    hm = np.full(n, -1, np.int64)
    for m, (dx, dy, _dz) in enumerate(moves):
        if dx == 0 and dy == 0:
            continue
        g = math.gcd(abs(int(dx)), abs(int(dy)))
        hm[m] = dirs.setdefault((int(dx) // g, int(dy) // g), len(dirs))
    nh = len(dirs) + 1
    turn = np.ones((nh, n), np.bool_)
    for (hx, hy), c in dirs.items():
        for m, (dx, dy, dz) in enumerate(moves):
            if hm[m] >= 0:
                pts = np.array([[0, 0, 0], [hx, hy, 0], [hx + dx, hy + dy, dz]], np.float64)
                turn[c, m] = float(yaw_deg(pts).max()) <= max_yaw_deg + 1e-9
    return hm, turn, nh


# -- the walk -------------------------------------------------------------------------------


@njit
def _potential0(v, occ, px, py, pz, reach, gx, gy, gz, cell_m, k_att, k_rep, rho0_m, dkeys, dvals, dcount):
    """``U(v)`` without the learned raise (see the module docstring)."""
    pxy = px * py
    ex = np.float64(v % px) - gx
    ey = np.float64((v // px) % py) - gy
    ez = np.float64(v // pxy) - gz
    u = k_att * cell_m * math.sqrt(ex * ex + ey * ey + ez * ez)
    rho = np.float64(_rho_cells(v, occ, px, py, pz, reach, dkeys, dvals, dcount)) * cell_m
    if rho < rho0_m:
        q = 1.0 / rho - 1.0 / rho0_m
        u += 0.5 * k_rep * q * q
    return u


@njit
def _closure(u0, h0, occ, px, py, offsets, req, block_off, vert, vert_anywhere, take_top_z, hm, turn, nh, s, t,
             lkeys, lvals, cap):
    """Whether state ``(u0, h0)`` is in a trap, and the trap's states (keys ``v nh + h``).

    Breadth-first over the states reachable from ``(u0, h0)`` by the walk's candidate
    moves (the same rules as :func:`_apf_chunk`), skipping states already dead. The
    state is in a trap when that set is exhausted without reaching the goal voxel:
    none of its states can reach the goal, so all are dead. ``(False, ...)`` when the
    goal is reached or more than ``cap`` states are found (nothing is proven).
    """
    nm = offsets.shape[0]
    nw = req.shape[1]
    nb = block_off.shape[0]
    slots = 1
    while slots < 2 * cap:
        slots *= 2
    seen = np.full(slots, -1, np.int64)
    queue = np.empty(cap, np.int64)
    blocked = np.zeros(nw, np.uint64)
    pxu = np.uint64(px)
    pyu = np.uint64(py)
    sx = np.uint64(s) % pxu
    sy = (np.uint64(s) // pxu) % pyu
    tx = np.uint64(t) % pxu
    ty = (np.uint64(t) // pxu) % pyu
    k0 = np.int64(u0) * nh + h0
    seen[_slot(seen, k0)] = k0
    queue[0] = k0
    n = 1
    head = 0
    while head < n:
        key = queue[head]
        head += 1
        u = np.uint64(key // nh)
        hu = key % nh
        _read_block(occ, u, block_off, nb, blocked)
        ux = u % pxu
        uy = (u // pxu) % pyu
        uz = np.int64(u // (pxu * pyu))
        in_start_col = ux == sx and uy == sy
        in_goal_col = ux == tx and uy == ty
        for m in range(nm):
            if not turn[hu, m]:
                continue
            v = np.int64(u + offsets[m])
            if vert[m] and not vert_anywhere:
                vz = v // (px * py)
                if not (in_goal_col or (in_start_col and max(uz, vz) <= take_top_z)):
                    continue
            bad = False
            for w in range(nw):
                if blocked[w] & req[m, w]:
                    bad = True
                    break
            if bad:
                continue
            if v == t:
                return False, queue, n
            hv = hu if hm[m] < 0 else hm[m]
            kv = v * nh + hv
            if _get(lkeys, lvals, kv, 0.0) == np.inf:
                continue
            sl = _slot(seen, kv)
            if seen[sl] == kv:
                continue
            if n == cap:
                return False, queue, n
            seen[sl] = kv
            queue[n] = kv
            n += 1
    return True, queue, n


@njit
def _apf_chunk(occ, px, py, pz, reach, offsets, req, block_off, vert, vert_anywhere, take_top_z, hm, turn, nh,
               s, t, gx, gy, gz, cell_m, k_att, k_rep, rho0_m, raise_u, dkeys, dvals, dcount, lkeys, lvals, lcount,
               walk, walk_h, walk_mv, trace, meta, walk_m, step_m, it_end, max_escapes, trap_per_esc):
    """Walk until the goal, iteration ``it_end``, ``max_escapes`` local minima or a dead start.

    A step chooses among the moves of the motion model (:mod:`uavfire.motion`):
    ``offsets`` their padded flat offsets, ``req[m]`` the block bits (words of 64)
    the segment of move ``m`` sweeps, ``block_off`` the padded offset of each block
    bit. ``vert[m]`` flags pure vertical moves, legal only in the start's column up
    to padded layer ``take_top_z`` and anywhere in the goal's column, unless
    ``vert_anywhere``. A move must also follow the current heading: ``turn[h, m]``
    (:func:`heading_tables`; ``hm[m]`` the heading it leaves, -1 keeps it). Every step
    is thus a legal move of the set whose turn keeps the yaw limit: pitch (eq. 13)
    and yaw (eq. 14) hold by construction.

    State ``(v, h)`` has key ``v nh + h``. ``dkeys``/``dvals``/``dcount`` is the
    distance cache, ``lkeys``/``lvals``/``lcount`` the learned raises of this query
    (an entry exists once the state is visited; ``inf`` marks a dead state).
    ``walk``, ``walk_h``, ``walk_mv`` hold the walk's padded indices, headings and the
    move that reached each entry. ``meta = [iteration, walk_len, escapes,
    oscillations, grow, next trap check, room]``: ``grow`` is set (and RUNNING
    returned) when a table needs room before the next step; ``walk_m[0]`` the length of the walk (m).
    ``trace[it]`` is the walk's length plus the straight-line distance left (m)
    after iteration ``it``.

    Traps: a set of states that can reach each other but not the goal (the walk bouncing
    inside it would raise them forever, since none is a dead end). Whenever the escape
    count reaches ``meta[5]`` (which then doubles) the walk checks whether the current
    state is in one (:func:`_closure`, up to ``trap_cap(esc, trap_per_esc)`` states) and marks all of
    its states dead if so; ``meta[6]`` is the room the learned table must have first.

    Returns
    -------
    KernelCode
        OK (goal reached), RUNNING (iteration limit of this chunk, or a table to
        grow), BUDGET (escape budget exhausted) or UNREACHABLE (the start is dead).
    """
    it = meta[0]
    n = meta[1]
    esc = meta[2]
    osc = meta[3]
    nm = offsets.shape[0]
    nw = req.shape[1]
    nb = block_off.shape[0]
    pxu = np.uint64(px)
    pyu = np.uint64(py)
    su = np.uint64(s)
    sx = su % pxu
    sy = (su // pxu) % pyu
    tu = np.uint64(t)
    tx = tu % pxu
    ty = (tu // pxu) % pyu
    blocked = np.zeros(nw, np.uint64)
    u = np.uint64(walk[n - 1])
    hu = walk_h[n - 1]
    code = KernelCode.RUNNING
    while it < it_end:
        if u == tu:
            break
        # room for this step's inserts (the table load stays <= 1/2)
        if 2 * (dcount[0] + nm + 1) > dkeys.shape[0] or 2 * (lcount[0] + 1) > lkeys.shape[0]:
            meta[4] = 1
            break
        if esc >= meta[5]:
            cap = trap_cap(esc, trap_per_esc)
            if 2 * (lcount[0] + cap) > lkeys.shape[0]:
                meta[4] = 1
                meta[6] = cap
                break
            meta[5] *= 2
            trapped, states, k = _closure(u, hu, occ, px, py, offsets, req, block_off, vert, vert_anywhere,
                                          take_top_z, hm, turn, nh, s, t, lkeys, lvals, cap)
            if trapped:  # nothing in it reaches the goal: all dead; the walk backs out below
                for q in range(k):
                    _put(lkeys, lvals, lcount, states[q], np.inf)
        _read_block(occ, u, block_off, nb, blocked)
        ux = u % pxu
        uy = (u // pxu) % pyu
        uz = np.int64(u // (pxu * pyu))
        in_start_col = ux == sx and uy == sy
        in_goal_col = ux == tx and uy == ty
        best = -1
        bh = hu
        bu = np.inf
        for m in range(nm):
            if not turn[hu, m]:
                continue
            if vert[m] and not vert_anywhere:
                v = np.int64(u + offsets[m])
                vz = v // (px * py)
                if not (in_goal_col or (in_start_col and max(uz, vz) <= take_top_z)):
                    continue
            bad = False
            for w in range(nw):
                if blocked[w] & req[m, w]:
                    bad = True
                    break
            if bad:
                continue
            v = np.int64(u + offsets[m])
            hv = hu if hm[m] < 0 else hm[m]
            pu = _potential0(v, occ, px, py, pz, reach, gx, gy, gz, cell_m, k_att, k_rep, rho0_m, dkeys, dvals,
                             dcount) + _get(lkeys, lvals, v * nh + hv, 0.0)
            if pu < bu:
                bu = pu
                best = m
                bh = hv
        su_slot = _slot(lkeys, np.int64(u) * nh + hu)  # the current state: visited, so present
        if best < 0 or bu == np.inf:
            # dead end: no candidate, or every candidate dead; this state can never reach the goal
            lvals[su_slot] = np.inf
            if n == 1:
                code = KernelCode.UNREACHABLE
                break
            # step back to the last state of the walk not (yet) known dead: one iteration
            while True:
                n -= 1
                walk_m[0] -= step_m[walk_mv[n]]
                if n == 1 or _get(lkeys, lvals, walk[n - 1] * nh + walk_h[n - 1], 0.0) != np.inf:
                    break
            u = np.uint64(walk[n - 1])
            hu = walk_h[n - 1]
        else:
            here = _potential0(np.int64(u), occ, px, py, pz, reach, gx, gy, gz, cell_m, k_att, k_rep, rho0_m, dkeys,
                               dvals, dcount) + lvals[su_slot]
            if bu >= here:
                # local minimum (or plateau): raise this state above its lowest candidate
                esc += 1
                if esc > max_escapes:
                    code = KernelCode.BUDGET
                    break
                lvals[su_slot] += bu + raise_u - here
            u = u + offsets[best]
            hu = bh
            key = np.int64(u) * nh + hu
            sl = _slot(lkeys, key)
            if lkeys[sl] == key:
                osc += 1
            else:
                lkeys[sl] = key
                lvals[sl] = 0.0
                lcount[0] += 1
            walk[n] = np.int64(u)
            walk_h[n] = hu
            walk_mv[n] = best
            n += 1
            walk_m[0] += step_m[best]
        ex = np.float64(u % pxu) - gx
        ey = np.float64((u // pxu) % pyu) - gy
        ez = np.float64(u // (pxu * pyu)) - gz
        trace[it] = walk_m[0] + cell_m * math.sqrt(ex * ex + ey * ey + ez * ez)
        it += 1
    meta[0] = it
    meta[1] = n
    meta[2] = esc
    meta[3] = osc
    if u == tu:
        return KernelCode.OK
    return code


@njit
def _table_for(n):
    """Empty keys and int64 values of a hash table with room for ``n`` entries (load <= 1/2)."""
    slots = 2
    while slots < 2 * n:
        slots *= 2
    return np.full(slots, -1, np.int64), np.empty(slots, np.int64)


@njit
def _cut_state_loops(keys):
    """Positions of the walk kept once every loop back to an earlier state is cut
    (a state's first visit is kept, the walk resumes after its last visit).

    ``at[k]`` is where state ``k`` was put in the output; an entry is current only while
    that output slot still holds ``k`` (cut entries are overwritten, never deleted).
    """
    tk, at = _table_for(keys.shape[0])
    out = np.empty(keys.shape[0], np.int64)
    n = 0
    for i in range(keys.shape[0]):
        k = keys[i]
        sl = _slot(tk, k)
        if tk[sl] == k and at[sl] < n and keys[out[at[sl]]] == k:
            n = at[sl] + 1  # the first visit stays; the walk resumes after this one
        else:
            tk[sl] = k
            at[sl] = n
            out[n] = i
            n += 1
    return out[:n]


@njit
def _cut_voxel_loops(vox, head, mv, vert, turn):
    """Positions kept once loops back to the same voxel with another heading are cut where that is legal.

    ``vox``, ``head``: the state-cut path; ``mv[i]`` the move from entry ``i - 1`` to
    ``i``. From entry ``i`` (heading ``H`` on arrival) the walk may jump to the last
    entry ``j`` on the same voxel and leave along ``mv[j + 1]`` if that move may follow
    ``H`` (``turn``) and, when it is vertical (it keeps the heading), ``H`` is the
    heading it had there; every later turn is then the same as before.
    """
    n = vox.shape[0]
    tk, last = _table_for(n)
    for i in range(n):
        sl = _slot(tk, vox[i])
        tk[sl] = vox[i]
        last[sl] = i
    out = np.empty(n, np.int64)
    k = 0
    i = 0
    while True:
        out[k] = i
        k += 1
        if i >= n - 1:
            break
        j = last[_slot(tk, vox[i])]
        if j > i and j < n - 1:
            m = mv[j + 1]
            if turn[head[i], m] and (not vert[m] or head[i] == head[j]):
                i = j  # on the same voxel, heading head[i]; the next entry turns as before
        i += 1
    return out[:k]


class APF:
    """APF planner: steepest descent on ``U`` with basin filling (see the module docstring).

    Parameters
    ----------
    cfg : APFConfig, optional
        Gains, escape and budgets; keyword arguments build one.
    """

    name = "apf"
    #: steps per kernel call between wall-clock checks (trap checks make some steps costly)
    chunk = 4096

    def __init__(self, cfg: APFConfig | None = None, **kw):
        self.cfg = config_or_kwargs(APFConfig, cfg, kw)
        self._lattice: LatticeTables | None = None
        self._headings: dict = {}

    @classmethod
    def from_config(cls, cfg: APFConfig) -> "APF":
        return cls(cfg)

    def prepare(self, grid: VoxelGrid) -> None:
        """Build the per-grid caches (sparse components; the distance cache starts empty) outside any timing."""
        distance_field_cells(grid, 1, self.reach(grid))
        sparse_components(grid)

    def reach(self, grid: VoxelGrid) -> int:
        """Cells the repulsion can see (``ceil(rho0 / cell)``)."""
        return int(math.ceil(self.cfg.influence_m / grid.cell_m))

    def tables(self, problem: Problem):
        """``(padded grid, offsets, req words, block offsets, vertical flags, anywhere, step cells, moves)``.

        ``problem.motion`` None: the 26 unit moves (no corner cutting); otherwise the
        problem's move set, whose segments' supercovers give the required bits.
        """
        grid, ms = problem.grid, problem.motion
        if ms is None:
            pg = grid.padded
            return (pg, pg.offsets_u, _GRID26_REQ, pg.block_offsets_u, _GRID26_VERT, True, MOVE_CELLS, MOVES)
        lt = self._lattice
        if lt is None or lt.grid is not grid or lt.ms is not ms:
            self._lattice = None  # drop the old tables before building new ones
            lt = self._lattice = LatticeTables(grid, ms)
        return (lt.pg, lt.offsets_u, lt.req, lt.block_off_u, lt.vert, bool(ms.vertical_anywhere), ms.cells, ms.moves)

    def headings(self, problem: Problem, moves: np.ndarray):
        """:func:`heading_tables` of the problem's moves: the yaw limit ``uav.max_yaw_deg``
        with a motion model, none on the 26 unit moves (MovingAI maps; as RRT*)."""
        lim = None if problem.motion is None else float(problem.uav.max_yaw_deg)
        key = (moves.tobytes(), lim)
        if key not in self._headings:
            self._headings[key] = heading_tables(moves, lim)
        return self._headings[key]

    def plan(self, problem: Problem) -> PlanResult:
        c = self.cfg
        t0 = time.perf_counter()
        err = problem.input_error()
        if err:
            return PlanResult(Status.INVALID_INPUT, message=err)
        grid = problem.grid
        if not sparse_components(grid).connected(problem.start, problem.goal):
            return PlanResult(Status.UNREACHABLE, runtime_s=time.perf_counter() - t0,
                              message=f"goal {problem.goal} is not face-connected to start {problem.start}")
        pg, offsets, req, block_off, vert, anywhere, step_cells, moves = self.tables(problem)
        hm, turn, nh = self.headings(problem, moves)
        reach = self.reach(grid)
        dist = distance_field_cells(grid, pg.pad, reach)
        if len(dist) > DIST_CACHE_MAX_ENTRIES:  # a cache, not a second grid: start it again
            dist.__init__(1 << 14, np.float32)
        learned = HashTable(LEARNED_SLOTS, np.float64)
        s = pg.index(problem.start)
        t = pg.index(problem.goal)
        gx, gy, gz = (float(v + pg.pad) for v in problem.goal)  # padded coordinates
        # the walk's arrays grow with it (doubling between kernel calls), not sized to the budget
        cap = min(c.max_iterations + 1, WALK_SLOTS)
        walk, walk_h, walk_mv = (np.empty(cap, np.int64) for _ in range(3))
        trace = np.empty(cap)
        walk[0], walk_h[0], walk_mv[0] = s, nh - 1, -1  # no heading yet
        _put(learned.keys, learned.vals, learned.count, np.int64(s) * nh + nh - 1, 0.0)
        meta = np.array([0, 1, 0, 0, 0, TRAP_CHECK_ESCAPES, 0], np.int64)
        walk_m = np.zeros(1)
        step_m = step_cells * grid.cell_m
        top = (pg.pz - 1) if problem.takeoff_top_z is None else int(problem.takeoff_top_z) + pg.pad
        nm = len(offsets)
        code = KernelCode.RUNNING
        timed_out = False
        while code == KernelCode.RUNNING and meta[0] < c.max_iterations:
            if meta[4]:  # a table needs room for the next step
                meta[4] = 0
                dist.reserve(nm + 1)
                learned.reserve(max(int(meta[6]), 1))
                meta[6] = 0
            if int(meta[0]) + 1 >= len(walk):  # full: iteration it writes walk[n], n <= it + 1, and trace[it]
                cap = min(2 * len(walk), c.max_iterations + 1)
                walk, walk_h, walk_mv, trace = (np.concatenate([a, np.empty(cap - len(a), a.dtype)])
                                                for a in (walk, walk_h, walk_mv, trace))
            end = min(int(meta[0]) + self.chunk, c.max_iterations, len(walk) - 1)
            code = _apf_chunk(pg.occ, pg.px, pg.py, pg.pz, reach, offsets, req, block_off, vert, anywhere, top, hm,
                              turn, nh, s, t, gx, gy, gz,
                              float(grid.cell_m), float(c.attract_gain), float(c.repulse_gain), float(c.influence_m),
                              float(c.raise_cells * c.attract_gain * grid.cell_m), dist.keys, dist.vals, dist.count,
                              learned.keys, learned.vals, learned.count, walk, walk_h, walk_mv, trace, meta, walk_m,
                              step_m, end, c.max_escapes, TRAP_STATES_PER_ESCAPE)
            code = KernelCode(code)
            if code == KernelCode.RUNNING and time.perf_counter() - t0 >= c.time_budget_s:
                timed_out = True
                break
        it, n, esc, osc = (int(v) for v in meta[:4])
        trace = trace[:it].copy()
        detail = f"{it} steps, {esc} local-minimum escapes, {osc} oscillations (revisits)"
        if code == KernelCode.UNREACHABLE:
            return PlanResult(Status.UNREACHABLE, iterations=it, converge_iter=converge_iteration(trace),
                              trace=trace, runtime_s=time.perf_counter() - t0,
                              message=f"goal {problem.goal} cannot be reached from {problem.start} within the motion "
                                      f"model and the yaw limit: every state the walk reached is a dead end; {detail}")
        if code != KernelCode.OK:
            if timed_out:
                why = f"time budget {c.time_budget_s} s"
            elif code == KernelCode.BUDGET:
                why = f"escape budget {c.max_escapes}"
            else:
                why = f"iteration budget {c.max_iterations}"
            return PlanResult(code.status, iterations=it, converge_iter=converge_iteration(trace), trace=trace,
                              runtime_s=time.perf_counter() - t0,
                              message=f"goal not reached within the {why} (APF is incomplete); {detail}")
        keep = _cut_state_loops(walk[:n] * nh + walk_h[:n])
        vox, head, mv = walk[keep], walk_h[keep], walk_mv[keep]
        vox = vox[_cut_voxel_loops(vox, head, mv, vert, turn)]
        path = pg.unravel(vox)
        runtime = time.perf_counter() - t0
        return finish_path(problem, path, iterations=it, converge_iter=converge_iteration(trace), trace=trace,
                           runtime_s=runtime, message=detail)
