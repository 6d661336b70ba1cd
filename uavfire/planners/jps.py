"""Jump point search on the 26-connected voxel grid (``grid26``): exact, fewer heap operations than A*.

The search is A* over *(voxel, incoming move)* states in which a state only generates
the moves a *canonical* optimal path may take next, and in which chains of states
with a single useful successor are jumped over instead of pushed (Harabor & Grastien
2011's jump points, for the 26 unit moves and our no-corner-cutting rule). Cost is path
length (eq. 6) and the heuristic is the 3D octile distance, as in exact A*
(:mod:`uavfire.planners.astar`); the result has the same optimal length (tested
against a Dijkstra reference and on every MovingAI Simple.3dmap scenario).

Why it is exact (docs/planners.md "jps" has the long form)
------------------------------------------------------------
*Canonical successors.* Let ``a`` be the move that reached voxel ``x`` from ``p = x - a``
and ``b`` a move out of ``x`` to ``n = x + b``. ``b`` is **pruned** at ``(x, a)`` when a
legal route from ``p`` to ``n`` of one move, or of two moves ``(b', a')``, lies inside
the 3x3x3 block around ``x`` and is either cheaper than ``a, b`` or equally cheap with
the more diagonal first move (``(rank b', rank a') > (rank a, rank b)``
lexicographically, rank = number of axes a move spans). Take, among the optimal paths to
the goal, one whose sequence of ranks is lexicographically greatest: no consecutive pair
of its moves can be pruned (a cheaper route would contradict optimality, an equally cheap
one with a greater rank pair would give a greater sequence). So that path uses only
unpruned moves, and A* over states that generate only unpruned moves finds its cost. The
table of routes (:func:`pruning_routes`) is built once from the move rule; in a free block
only the *natural* moves remain (those whose axes and signs are a subset of ``a``'s: 7
after a 3-axis move, 3 after a 2-axis one, 1 after a straight one).

*States, ties.* A voxel keeps its best ``g`` and the set of incoming moves that reach it
at that cost (a 26-bit mask, and the subset already expanded): a move arriving at equal
cost after the voxel was expanded pushes it again and only the new moves are expanded,
scanning only the successors they add (the others were scanned from the same voxel at the
same cost).
States at a higher cost than the voxel's best are never on an optimal path and are
dropped. ``g`` values that differ by less than :data:`TIE_CELLS` are the same cost
written in another order of sqrt 2 and sqrt 3 terms.

*Jumps.* A state whose only unpruned successor is to continue along its move (a straight
move in free space) is not pushed: the scan steps on. A diagonal state is stepped over
too when each of its other successors is a natural sub-move whose own scan dies (reaches
a state without successors, never passing the goal): such a branch cannot reach the goal.
A scan stops, and pushes the voxel it stands on, at the goal, at a state with another
successor, or once its ``f`` exceeds the expanded voxel's ``f`` by more than the slack
(:attr:`JPSConfig.jump_slack_cells` for straight scans and a diagonal's sub-scans,
:attr:`JPSConfig.diagonal_slack_cells` for a diagonal's own steps; A* would defer such a
voxel anyway). Pushing a state instead of stepping over it is always allowed, so the slacks
trade scan length against heap work and never change the cost.

The kernel sees flat arrays and scalars only: the padded occupancy as an x-major bitset
and three bitsets of where a voxel's cross-section changes along x, y and z
(:func:`scan_bitsets`: a straight scan reads 64 voxels' worth of its line at once), the
block's row offsets, the successor memo, the jump points' hash table and the heap; the
move and pruning tables are module globals (numba freezes them into the kernel). There are
no per-voxel search arrays: a job holds half the occupancy's bytes in bitsets and a table
of a few MB.
Between two consecutive jump points the path is a straight run of one unit move, and
:func:`_trace` writes out every voxel of it, so the planner returns the same waypoint form
(26-moves, voxel by voxel) as exact A*.
"""

from __future__ import annotations

import functools
import itertools
import time

import numpy as np

from uavfire._numba import borrowed, ctlz, cttz, njit, prefetch
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, VoxelGrid
from uavfire.planners.astar import HEAP_START
from uavfire.planners.common import KernelCode, config_or_kwargs, octile_cells
from uavfire.planners.heap import entry_heap_grow, entry_heap_new, entry_heap_pop_bottom_up, entry_heap_push
from uavfire.problem import PlanResult, Problem, Status, finish_path, is_lattice
from uavfire.planners.configs import (DIAGONAL_SLACK_CELLS, JUMP_SLACK_CELLS, MAX_SLACK_CELLS,  # noqa: F401 - re-exported
                                      MOTION_MODEL, JPSConfig)

#: two costs (cells) closer than this are the same sum of 1, sqrt 2, sqrt 3 in another order
#: (distinct sums over city-sized paths differ by far more, ~1e-7)
TIE_CELLS = 1e-9
#: pseudo-move of the start voxel: every legal move is a successor
START_MOVE = 26

_NMOVES = len(MOVES)
_RANK = np.count_nonzero(MOVES, axis=1).astype(np.int64)


def _block_bit(d) -> int:
    return int((d[0] + 1) + 3 * (d[1] + 1) + 9 * (d[2] + 1))


@functools.lru_cache(maxsize=None)
def _box_bits(src: tuple, m: tuple):
    """Block bits (around ``x`` = origin) of the box of unit move ``m`` from ``src`` (both
    tuples of ints), the source excluded; None if a voxel of it lies outside the block.
    Memoised: :func:`pruning_routes` asks for about 700 distinct boxes 2,664 times."""
    bits = 0
    for e in itertools.product(*({0, c} for c in m)):
        if e == (0, 0, 0):
            continue
        v = (src[0] + e[0], src[1] + e[1], src[2] + e[2])
        if max(abs(v[0]), abs(v[1]), abs(v[2])) > 1:
            return None
        bits |= 1 << _block_bit(v)
    return bits


#: move index of each unit offset (the tables below look offsets up ~7,000 times at import)
_MOVE_INDEX = {tuple(int(c) for c in m): k for k, m in enumerate(MOVES)}


def _move_index(d) -> int | None:
    return _MOVE_INDEX.get(tuple(int(c) for c in d))


def natural_moves(a: int) -> int:
    """Mask of the moves whose axes and signs are a subset of move ``a``'s (itself included)."""
    out = 0
    for b, m in enumerate(MOVES):
        if all(c == 0 or c == ca for c, ca in zip(m, MOVES[a])):
            out |= 1 << b
    return out


def pruning_routes(eps: float = 1e-9):
    """For each incoming move ``a`` and outgoing move ``b``, the routes that prune ``b`` (module docstring).

    Returns
    -------
    list of list of (b, mask)
        Per ``a``: each route from ``p = -a`` to ``n = b`` (cells relative to ``x``) of one
        move, or of two moves ``(b', a')`` with a greater rank pair at equal cost or a lower
        cost, lying inside the 3x3x3 block; ``mask`` holds the block bits the route needs
        free. ``b = -a`` (straight back to ``p``) gets the empty mask: always pruned.
    """
    # plain tuples and floats: numpy element access in these 26^3 inner steps was most of the
    # import time of this module (0.25-0.5 s of every process that imports uavfire.config)
    moves = [tuple(int(c) for c in m) for m in MOVES]
    cells = [float(c) for c in MOVE_CELLS]
    rank = [int(r) for r in _RANK]
    out = []
    for a, ma in enumerate(moves):
        p = tuple(-c for c in ma)
        rows = []
        for b, n in enumerate(moves):
            base = cells[a] + cells[b]
            if n == p:
                rows.append((b, 0))
                continue
            c = _MOVE_INDEX.get((n[0] - p[0], n[1] - p[1], n[2] - p[2]))
            if c is not None:  # one move p -> n: always cheaper than two (triangle inequality)
                bits = _box_bits(p, moves[c])
                if bits is not None:
                    rows.append((b, bits))
            for b1, m1 in enumerate(moves):
                q = (p[0] + m1[0], p[1] + m1[1], p[2] + m1[2])
                if q == (0, 0, 0) or max(abs(q[0]), abs(q[1]), abs(q[2])) > 1:
                    continue  # through x is the route itself; outside the block is not looked at
                a1 = _MOVE_INDEX.get((n[0] - q[0], n[1] - q[1], n[2] - q[2]))
                if a1 is None:
                    continue
                cost = cells[b1] + cells[a1]
                tie_better = abs(cost - base) <= eps and (rank[b1], rank[a1]) > (rank[a], rank[b])
                better = cost < base - eps or tie_better
                if not better:
                    continue
                b1bits, a1bits = _box_bits(p, m1), _box_bits(q, moves[a1])
                if b1bits is not None and a1bits is not None:
                    rows.append((b, b1bits | a1bits))
        out.append(sorted(set(rows)))
    return out


def _tables():
    routes = pruning_routes()
    lo = np.zeros(_NMOVES + 1, np.int64)
    hi = np.zeros(_NMOVES + 1, np.int64)
    rb, rm = [], []
    for a, rows in enumerate(routes):
        lo[a] = len(rb)
        rb += [b for b, _ in rows]
        rm += [m for _, m in rows]
        hi[a] = len(rb)
    lo[START_MOVE] = hi[START_MOVE] = len(rb)  # the start: nothing pruned
    nat = np.array([natural_moves(a) for a in range(_NMOVES)] + [(1 << _NMOVES) - 1], np.uint32)
    return lo, hi, np.array(rb, np.int64), np.array(rm, np.uint64), nat


# Tables as globals: numba freezes them into the kernel as constants.
_ALT_LO, _ALT_HI, _ALT_B, _ALT_MASK, _NAT = _tables()
_REQ = MOVE_REQUIRED.astype(np.uint64)
_COST = MOVE_CELLS.copy()
_DX, _DY, _DZ = (np.ascontiguousarray(MOVES[:, k]) for k in range(3))
_RANKS = _RANK.copy()
#: axis (0 x, 1 y, 2 z) and sign of each move's first nonzero component (the axis of a straight move)
_AXIS = np.array([int(np.flatnonzero(m)[0]) for m in MOVES], np.int64)
_SIGN = np.array([int(m[np.flatnonzero(m)[0]]) for m in MOVES], np.int64)
_ALL = np.uint32((1 << _NMOVES) - 1)
#: the moves of rank 2 and 3
_DIAGONALS = np.uint32(sum(1 << b for b in range(_NMOVES) if _RANK[b] > 1))
#: log2 of the successor memo's slots (:func:`_successors`): 128 KB, shared by every query. A few
#: thousand distinct (move, block) keys occur per map (4,223 misses in the 8.6 M lookups of the
#: 50 M-voxel map's six queries, from 2,774 with 2 MB); a table that stays in L2 answers a lookup
#: in a dozen cycles, one larger than L2 in about fifty (0.89x JPS's time on that map)
_MEMO_BITS = 14
MEMO_SLOTS = 1 << _MEMO_BITS
#: the incoming-mask bit that marks the start voxel (no parent)
_START_BIT = np.uint32(1 << START_MOVE)


@njit(inline="always")
def _block_mask(xbits, u, row_off):
    """27-bit mask of the blocked voxels of the 3x3x3 block around padded index ``u``.

    ``xbits`` is the occupancy as a bitset in x-major order (:func:`scan_bitsets`) and
    ``row_off`` the bit offsets of the block's 9 rows (:func:`row_offsets`): a row's three
    voxels are three consecutive bits, which are the row's three block bits (bit
    ``(dx + 1) + 3 (dy + 1) + 9 (dz + 1)``), so the block is 9 two-word reads instead of 27
    byte reads.
    """
    blocked = np.uint64(0)
    for k in range(9):
        blocked |= (_window(xbits, u + row_off[k]) & np.uint64(7)) << np.uint64(3 * k)
    return blocked


@njit
def _window(bits, i):
    """The 64 bits of bitset ``bits`` from bit ``i`` on (bit 0 of the result is bit ``i``)."""
    w = i >> np.uint64(6)
    o = i & np.uint64(63)
    # (hi << 1) << (63 - o): no shift by 64 when o = 0
    return (bits[w] >> o) | ((bits[w + np.uint64(1)] << np.uint64(1)) << (np.uint64(63) - o))


#: bits before a bitset's first voxel, so a window ending at any voxel starts inside the array
_FRONT = 64


#: the three axis-major voxel orders as transposes of the padded ``(pz, py, px)`` array: ``(j, i, p)``
#: with ``p`` along the axis (x: ``(z, y, x)``, y: ``(z, x, y)``, z: ``(y, x, z)``)
_AXIS_ORDERS = ((0, 1, 2), (0, 2, 1), (1, 2, 0))


def scan_bitsets(occ_padded: np.ndarray) -> np.ndarray:
    """The padded occupancy (``(pz, py, px)``) as the four bitsets the scans read.

    Row 0 holds bit ``_FRONT + i`` = voxel blocked, ``i`` its x-major index
    (``x + px (y + py z)``): a voxel's 3x3x3 block is 9 reads of it (:func:`_block_mask`).
    Row ``1 + axis`` holds the *change bits* along x, y or z, in that axis's major order
    (x-major as row 0, y-major ``y + py (x + px z)``, z-major ``z + pz (x + px y)``): bit
    ``_FRONT + i`` set where the voxel's cross-section (the 3x3 voxels around it across the
    axis) differs from the previous voxel's along the axis, or where that is not known (the
    grid's first and last words). A straight scan finds where its block can next change in
    one 64-bit read per 64 voxels (:func:`_constant_run`) instead of one read of each of its
    9 rows. Half the occupancy's bytes; built once per grid.
    """
    occ = occ_padded != 0
    n = occ.size
    words = (n + _FRONT + 127) // 64 + 1
    out = np.zeros((4, words), np.uint64)
    pz, py, px = occ.shape
    for axis, order in enumerate(_AXIS_ORDERS):
        bits = out[0] if axis == 0 else np.zeros(words, np.uint64)
        packed = np.packbits(np.ascontiguousarray(occ.transpose(order)).reshape(-1), bitorder="little")
        bits.view(np.uint8)[_FRONT // 8: _FRONT // 8 + packed.size] = packed
        rl, ni = ((px, py), (py, px), (pz, px))[axis]
        offs = np.array([rl * (i + ni * j) for j in (-1, 0, 1) for i in (-1, 0, 1)], np.int64)
        _change_words(bits, offs, out[1 + axis])
    return out


@njit
def _change_words(bits, offs, out):
    """Change bits (:func:`scan_bitsets`) of the axis-major occupancy bitset ``bits`` into ``out``.

    ``offs`` are the bit offsets of the 9 rows of a cross-section from its centre. A word
    whose rows would be read outside ``bits`` is all ones: a change bit set where nothing
    changes only ends a scan's run early, one clear where something changes would be wrong.
    """
    lo = np.int64(0)
    hi = np.int64(0)
    for o in offs:
        lo = min(lo, o)
        hi = max(hi, o)
    last = 64 * np.int64(bits.shape[0]) - 128  # a window reads two words
    ones = ~np.uint64(0)
    for w in range(out.shape[0]):
        b = 64 * np.int64(w)
        if b + lo - 1 < 0 or b + hi > last:
            out[w] = ones
            continue
        acc = np.uint64(0)
        for o in offs:
            acc |= _window(bits, np.uint64(b + o)) ^ _window(bits, np.uint64(b + o - 1))
        out[w] = acc


def row_offsets(px: int, py: int) -> np.ndarray:
    """Bit offsets (two's complement uint64) in the x-major bitset of the 9 rows of the block
    around ``u``, each from its ``x - 1`` voxel, in block-bit order (``k = (dy + 1) + 3 (dz + 1)``)."""
    return np.array([_FRONT - 1 + dy * px + dz * px * py for dz in (-1, 0, 1) for dy in (-1, 0, 1)],
                    np.int64).view(np.uint64)


@njit(inline="always")
def _ctz(x):
    """Trailing zeros of a nonzero uint64."""
    return cttz(x)


@njit(inline="always")
def _clz(x):
    """Leading zeros of a nonzero uint64."""
    return ctlz(x)


@njit(inline="always")
def _successors(blocked, a, memo):
    """Mask of the unpruned legal moves out of a voxel with block mask ``blocked``, reached by move ``a``.

    ``memo`` caches the answer per ``(a, blocked)`` (it depends on nothing else): a direct-mapped
    table of :data:`MEMO_SLOTS` uint64 words, ``key << 32 | answer``, key ``a << 27 | blocked``
    plus one (0 = empty).
    """
    if blocked == 0:
        return _NAT[a]
    key = ((np.uint64(a) << np.uint64(27)) | blocked) + np.uint64(1)
    slot = ((key * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(64 - _MEMO_BITS))
    w = memo[slot]
    if w >> np.uint64(32) == key:
        return np.uint32(w & np.uint64(0xFFFFFFFF))
    legal = np.uint32(0)
    for b in range(26):
        if blocked & _REQ[b] == 0:
            legal |= np.uint32(1 << b)
    for k in range(_ALT_LO[a], _ALT_HI[a]):
        if blocked & _ALT_MASK[k] == 0:
            legal &= ~np.uint32(1 << _ALT_B[k])
    memo[slot] = (key << np.uint64(32)) | np.uint64(legal)
    return legal


@njit(inline="always")
def _successors_of(blocked, moves, memo):
    """Union of :func:`_successors` over the incoming moves of mask ``moves`` (bit 26: the start)."""
    succ = np.uint32(0)
    if moves & _START_BIT:
        succ = _successors(blocked, START_MOVE, memo)
    moves &= _ALL
    while moves:
        a = _lowest(moves)
        moves &= moves - np.uint32(1)
        succ |= _successors(blocked, a, memo)
    return succ


@njit
def _step(u, b, px, pxy):
    return u + np.uint64(_DX[b] + _DY[b] * px + _DZ[b] * pxy)


#: per axis, the block bits of the block's middle slice across the axis (the voxel's own cross-section)
_MID = np.array([sum(1 << _block_bit(d) for d in itertools.product((-1, 0, 1), repeat=3) if d[axis] == 0)
                 for axis in range(3)], np.uint64)
#: per axis, the block-bit distance between neighbours along it (x 1, y 3, z 9)
_AXIS_SHIFT = np.array([1, 3, 9], np.uint64)


@njit(inline="always")
def _run_block(bv, axis):
    """The block of a voxel whose cross-section along ``axis`` is that of the voxel with block ``bv``
    on both sides too (the block of the voxels of a constant run, :func:`_constant_run`)."""
    m = bv & _MID[axis]
    sh = _AXIS_SHIFT[axis]
    return m | (m << sh) | (m >> sh)


@njit(inline="always")
def _change_bit(rowbits, e, x, y, z, px, py, pz):
    """Index in the flat scan bitsets of voxel ``(x, y, z)``'s change bit along straight move ``e``'s axis."""
    axis = _AXIS[e]
    if axis == 0:
        a = x + px * (y + py * z)
    elif axis == 1:
        a = y + py * (x + px * z)
    else:
        a = z + pz * (x + px * y)
    # the axis's bits are a slice of the flat array: an offset, not a view (a view is an array
    # object whose reference count numba updates at every call)
    return np.int64((1 + axis) * rowbits + _FRONT) + a


@njit(inline="always")
def _prefetch_scans(axbits, rowbits, moves, x, y, z, px, py, pz):
    """Prefetch the first change word of each straight move of ``moves`` from ``(x, y, z)``.

    The scans from one voxel start on unrelated cache lines, and the first read of each was
    the most expensive instruction of a scan (``perf``): asked for together, the misses overlap.
    """
    while moves:
        e = _lowest(moves)
        moves &= moves - np.uint32(1)
        if _RANKS[e] == 1:
            bit = _change_bit(rowbits, e, x, y, z, px, py, pz)
            prefetch(axbits, (bit + 1 if _SIGN[e] > 0 else bit - 63) >> 6)


@njit(inline="always")
def _constant_run(axbits, rowbits, e, x, y, z, px, py, pz):
    """How many voxels after ``(x, y, z)`` along the straight move ``e`` have the block of a run of
    ``(x, y, z)``'s cross-section (:func:`_run_block`); 0 or more.

    The cross-section is the same on ``[pos, p1)``, ``p1`` the next change bit along the axis
    (:func:`scan_bitsets`), so the voxels ``pos + 1 .. p1 - 2`` (whose blocks lie inside it)
    have that block: one read of 64 change bits per 64 voxels (the grid's blocked border is a
    change on every scan line, so the loop ends).
    """
    bit = _change_bit(rowbits, e, x, y, z, px, py, pz)
    k = 0
    if _SIGN[e] > 0:
        while True:
            w = _window(axbits, np.uint64(bit + 1 + k))  # bit 0: the voxel pos + 1 + k
            if w:
                return max(k + _ctz(w) - 1, 0)
            k += 64
    while True:
        w = _window(axbits, np.uint64(bit - 63 - k))  # bit 63: the voxel pos - k
        if w:
            # the last change at or below pos - k, at pos - k - clz: constant from there to pos
            return max(k + _clz(w) - 1, 0)
        k += 64


@njit
def _jump1(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, u, bu, e, gu, dx, dy, dz, fcap):
    """Scan straight along move ``e`` from ``u`` (block ``bu``, cost ``gu``, ``dx, dy, dz`` to the goal).

    Returns ``(found, v, gv, dx, dy, dz)``: ``found`` with the jump point ``v`` (the goal,
    a state with another successor, or ``f > fcap``), or not found (the scan died).

    Runs of voxels with one and the same block whose only successor is ``e`` are stepped
    over 64 at a time (:func:`_constant_run`): there only the goal and the ``f`` cap can stop
    the scan, and both are found without visiting the voxels (``f`` does not decrease along
    a scan: the heuristic is consistent). The run's block comes from the block of the voxel
    it starts at (:func:`_run_block`), which the scan has already read.
    """
    v = u
    bv = bu
    gv = gu
    ax = _AXIS[e]
    only = np.uint32(1 << e)
    while True:
        k = 0
        # unless the next voxel is already over the cap (most scans across the goal's direction)
        if fcap == np.inf or _f_after(gv, dx, dy, dz, e, 1) <= fcap:
            k = _constant_run(axbits, rowbits, e, dx + tx, dy + ty, dz + tz, px, py, pz)
            if k > 0 and _successors(_run_block(bv, ax), e, memo) != only:
                k = 0
        if k > 0:
            # the goal on the run: stop on it (it is a jump point)
            if ax == 0:
                on_line, to_goal = dy == 0 and dz == 0, -dx * _DX[e]
            elif ax == 1:
                on_line, to_goal = dx == 0 and dz == 0, -dy * _DY[e]
            else:
                on_line, to_goal = dx == 0 and dy == 0, -dz * _DZ[e]
            stop = k + 1
            if on_line and 0 < to_goal <= k:
                stop = to_goal
            if fcap < np.inf and _f_after(gv, dx, dy, dz, e, k) > fcap:  # the first voxel over the cap (binary search)
                lo, hi = 0, k  # f(lo) <= fcap < f(hi)
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if _f_after(gv, dx, dy, dz, e, mid) > fcap:
                        hi = mid
                    else:
                        lo = mid
                stop = min(stop, hi)
            n = min(stop, k)
            v = _advance(v, e, n, px, pxy)
            gv += n * _COST[e]
            dx += n * _DX[e]
            dy += n * _DY[e]
            dz += n * _DZ[e]
            if stop <= k:
                return True, v, gv, dx, dy, dz
        v = _step(v, e, px, pxy)
        gv += _COST[e]
        dx += _DX[e]
        dy += _DY[e]
        dz += _DZ[e]
        if v == t or (fcap < np.inf and gv + octile_cells(abs(dx), abs(dy), abs(dz)) > fcap):
            return True, v, gv, dx, dy, dz
        bv = _block_mask(axbits, v, block_off)
        s = _successors(bv, e, memo)
        if s == 0:
            return False, v, gv, dx, dy, dz
        if s != only:
            return True, v, gv, dx, dy, dz


@njit(inline="always")
def _f_after(gv, dx, dy, dz, e, n):
    """``f`` of the voxel ``n`` straight moves ``e`` ahead."""
    return gv + n * _COST[e] + octile_cells(abs(dx + n * _DX[e]), abs(dy + n * _DY[e]), abs(dz + n * _DZ[e]))


@njit
def _advance(u, e, n, px, pxy):
    return u + np.uint64(n * (_DX[e] + _DY[e] * px + _DZ[e] * pxy))


@njit
def _jump2(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, u, b, gu, dx, dy, dz, fcap, fsub):
    """Scan along the 2-axis move ``b``: step on while its straight sub-scans die (see :func:`_jump1`).

    ``fcap`` caps the diagonal's own steps, ``fsub`` its sub-scans (a sub-scan stopped by its cap
    counts as alive, so a tight ``fsub`` would stop the diagonal at once)."""
    v = u
    gv = gu
    while True:
        v = _step(v, b, px, pxy)
        gv += _COST[b]
        dx += _DX[b]
        dy += _DY[b]
        dz += _DZ[b]
        if v == t or (fcap < np.inf and gv + octile_cells(abs(dx), abs(dy), abs(dz)) > fcap):
            return True, v, gv, dx, dy, dz
        bv = _block_mask(axbits, v, block_off)
        s = _successors(bv, b, memo)
        if s & ~_NAT[b]:
            return True, v, gv, dx, dy, dz
        rest = s & ~np.uint32(1 << b)
        _prefetch_scans(axbits, rowbits, rest, dx + tx, dy + ty, dz + tz, px, py, pz)
        while rest:
            e = _lowest(rest)
            rest &= rest - np.uint32(1)
            if _jump1(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, v, bv, e, gv, dx, dy, dz,
                      fsub)[0]:
                return True, v, gv, dx, dy, dz
        if not s & np.uint32(1 << b):
            return False, v, gv, dx, dy, dz


@njit
def _jump3(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, u, b, gu, dx, dy, dz, fcap, fsub):
    """Scan along the 3-axis move ``b``: step on while its 2-axis and straight sub-scans die (caps: :func:`_jump2`)."""
    v = u
    gv = gu
    while True:
        v = _step(v, b, px, pxy)
        gv += _COST[b]
        dx += _DX[b]
        dy += _DY[b]
        dz += _DZ[b]
        if v == t or (fcap < np.inf and gv + octile_cells(abs(dx), abs(dy), abs(dz)) > fcap):
            return True, v, gv, dx, dy, dz
        bv = _block_mask(axbits, v, block_off)
        s = _successors(bv, b, memo)
        if s & ~_NAT[b]:
            return True, v, gv, dx, dy, dz
        rest = s & ~np.uint32(1 << b)
        _prefetch_scans(axbits, rowbits, rest, dx + tx, dy + ty, dz + tz, px, py, pz)
        while rest:
            e = _lowest(rest)
            rest &= rest - np.uint32(1)
            if _RANKS[e] == 1:
                live = _jump1(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, v, bv, e, gv, dx, dy, dz,
                              fsub)[0]
            else:
                live = _jump2(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, v, e, gv, dx, dy, dz, fcap,
                              fsub)[0]
            if live:
                return True, v, gv, dx, dy, dz
        if not s & np.uint32(1 << b):
            return False, v, gv, dx, dy, dz


@njit(inline="always")
def _lowest(mask):
    """Index of the lowest set bit of a nonzero uint32."""
    return cttz(mask)


@njit(inline="always")
def _home(tab, v):
    """The slot where voxel ``v``'s probe run in the table starts (:func:`_slot`)."""
    return ((v * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(32)) & np.uint64(tab.shape[0] - 1)


@njit
def _slot(tab, v, gen):
    """Slot of voxel ``v`` in this query's table: its entry, or (``stamp != gen``) the free slot it goes in.

    Open addressing with linear probing; an entry of another query is a free slot. A query
    never deletes, so its entries form unbroken probe runs and the first free slot ends a search.
    """
    mask = np.uint64(tab.shape[0] - 1)
    i = _home(tab, v)
    while True:
        e = tab[i]
        if e.stamp != gen or e.key == v:
            return i
        i = (i + np.uint64(1)) & mask


@njit
def _trace(t, tab, gen, px, pxy):
    """Padded indices from the start to ``t``: every voxel of the straight runs between jump points."""
    n = 1
    v = t
    e = tab[_slot(tab, v, gen)]
    while not e.inmask & _START_BIT:
        w = np.int64(e.parent)
        n += _run_length(np.int64(v), w, px, pxy)
        v = np.uint64(w)
        e = tab[_slot(tab, v, gen)]
    out = np.empty(n, np.int64)
    k = n - 1
    v = t
    out[k] = np.int64(v)
    e = tab[_slot(tab, v, gen)]
    while not e.inmask & _START_BIT:
        w = np.int64(e.parent)
        steps = _run_length(np.int64(v), w, px, pxy)
        step = (np.int64(v) - w) // steps
        for i in range(1, steps + 1):
            out[k - i] = np.int64(v) - i * step
        k -= steps
        v = np.uint64(w)
        e = tab[_slot(tab, v, gen)]
    return out


@njit
def _run_length(v, w, px, pxy):
    """Unit moves between padded indices ``w`` and ``v`` on one straight run (the largest axis gap)."""
    ax = abs((v % px) - (w % px))
    ay = abs(((v // px) % (pxy // px)) - ((w // px) % (pxy // px)))
    az = abs((v // pxy) - (w // pxy))
    return max(ax, max(ay, az))


@njit
def _relax(v, gv, b, u, fv, tab, gen, h, size, count):
    """Record jump point ``v`` reached from ``u`` by move ``b`` at cost ``gv``; returns the heap size and entries."""
    bit = np.uint32(1 << b)
    r = tab[_slot(tab, v, gen)]
    if r.stamp != gen:
        r.stamp = gen
        r.key = v
        count += 1
    elif gv >= r.g - TIE_CELLS:
        if gv > r.g + TIE_CELLS or r.inmask & bit:
            return size, count
        r.inmask |= bit  # the same cost by another move: its successors are wanted too
        if r.done == 0:
            return size, count  # still open: the pending entry expands it
        return entry_heap_push(h, size, v, fv, r.g), count
    r.g = gv
    r.parent = np.uint32(u)
    r.inmask = bit
    r.done = np.uint32(0)
    return entry_heap_push(h, size, v, fv, gv), count


@njit
def _jps_kernel(axbits, rowbits, px, py, pz, block_off, memo, s, t, max_exp, slack, slack_diag, tab, gen, h, size, count,
                expansions):
    """Jump point search from padded index ``s`` to ``t``, resumable when the heap or the table fills.

    Parameters
    ----------
    axbits : uint64[:]
        The padded occupancy (the border blocked) as an x-major bitset, then its change bits along
        x, y and z (:func:`scan_bitsets`), flattened: axis ``k``'s starts at bit ``(1 + k) rowbits``.
    rowbits : int
        Bits per bitset.
    px, py, pz : int
        Padded extents.
    block_off : uint64[9]
        Bit offsets of the 9 rows of a voxel's block in the x-major bitset (:func:`row_offsets`).
    memo : uint64[MEMO_SLOTS]
        The successor memo (:func:`_successors`), kept across queries.
    s, t : int
        Start and goal padded indices.
    max_exp : int
        Expansion budget (pops that expand a voxel).
    slack, slack_diag : float
        A straight scan (or a diagonal's sub-scan), and a diagonal's own step, stops and pushes
        where ``f`` exceeds the expanded voxel's by more (cells); ``5 (px + py + pz)`` or more,
        which no scan can reach, is no cap (the default straight slack).
    tab : ENTRY[:]
        The jump points' hash table (:data:`ENTRY`, a power of two of slots, :func:`_slot`): per
        jump point ``key`` (its padded index), ``stamp`` (``gen``: of this query; any other value:
        a free slot), ``g`` (best cost), ``parent`` (the jump point it was first reached from at
        that cost), ``inmask`` (incoming moves at that cost; bit 26: the start) and ``done``
        (those expanded). Jump points are few and scattered: a table that stays in cache costs
        less than a per-voxel array whose every touch is a cache (and TLB) miss on a 100 M-voxel grid.
    gen : int
        This query's generation.
    h : float64[:]
        The entry heap (:func:`~uavfire.planners.heap.entry_heap_new`); never grown here:
        with fewer than 26 free entries the kernel returns ``RUNNING`` to be grown and resumed.
    size, count, expansions : int
        0, 0, 0 to start (heap entries, table entries, expansions); the returned values to
        resume after ``RUNNING`` (the heap or the table was nearly full: the caller grows it).

    Returns
    -------
    code, expansions, cost_cells, size, count, path
        As :func:`~uavfire.planners.astar._astar_kernel`, with the table's entries; ``path``
        holds every voxel.
    """
    axbits, block_off, memo, tab, h = borrowed(axbits), borrowed(block_off), borrowed(memo), borrowed(tab), borrowed(h)
    gen = np.uint32(gen)
    pxu = np.uint64(px)
    pyu = np.uint64(py)
    pxy = px * py
    s = np.uint64(s)
    t = np.uint64(t)
    tx = np.int64(t % pxu)
    r = t // pxu
    ty = np.int64(r % pyu)
    tz = np.int64(r // pyu)
    room = h.shape[0] // 3 - 26
    # along a scan (a diagonal, then a straight sub-scan) g grows by at most (sqrt 3 + 1) and h is
    # at most sqrt 3 times the largest extent, so f never exceeds the expanded voxel's by more
    no_cap = 5.0 * (px + py + pz)
    # one expansion's jump points, by the move that found them, relaxed after its scans
    found_v = np.empty(26, np.uint64)
    found_g = np.empty(26, np.float64)
    found_f = np.empty(26, np.float64)
    # at most half full after an expansion's 26 insertions: short probe runs
    table_room = tab.shape[0] // 2 - 26
    if size == 0 and expansions == 0:
        r = s // pxu
        rs = tab[_slot(tab, s, gen)]
        rs.stamp = gen
        rs.key = s
        count = 1
        rs.g = 0.0
        rs.inmask = _START_BIT
        rs.done = np.uint32(0)
        size = entry_heap_push(h, 0, s, octile_cells(abs(np.int64(s % pxu) - tx), abs(np.int64(r % pyu) - ty),
                                                    abs(np.int64(r // pyu) - tz)), 0.0)
    while size > 0:
        if size > room or count > table_room:
            return KernelCode.RUNNING, expansions, np.inf, size, count, np.empty(0, np.int64)
        # entry_heap_pop's result and heap after it, with one compare a level on the way down (inlined)
        u, fu, gu, size = entry_heap_pop_bottom_up(h, size)
        ru = tab[_slot(tab, u, gen)]
        if gu > ru.g + TIE_CELLS:
            continue  # stale: a cheaper entry exists
        pending = ru.inmask & ~ru.done
        if pending == 0:
            continue
        done = ru.done
        ru.done |= pending
        expansions += 1
        if u == t:
            return KernelCode.OK, expansions, ru.g, size, count, _trace(t, tab, gen, np.int64(px), np.int64(pxy))
        if expansions >= max_exp:
            return KernelCode.BUDGET, expansions, np.inf, size, count, np.empty(0, np.int64)
        blocked = _block_mask(axbits, u, block_off)
        succ = _successors_of(blocked, pending, memo)
        if done:
            # expanded before at this cost by other moves (a tie): their scans were run from the same
            # voxel at the same g and found what these would (relaxing it again changes nothing).
            # 9.7 % of the expansions on the 50 M-voxel map are such re-expansions
            succ &= ~_successors_of(blocked, done, memo)
        r = u // pxu
        dx = np.int64(u - r * pxu) - tx
        dy = np.int64(r % pyu) - ty
        dz = np.int64(r // pyu) - tz
        # a slack no scan can exceed is no cap: the scans then skip their f tests
        fcap = fu + slack if slack < no_cap else np.inf
        fcap_diag = fu + slack_diag if slack_diag < no_cap else np.inf
        gu = ru.g
        _prefetch_scans(axbits, rowbits, succ, dx + tx, dy + ty, dz + tz, px, py, pz)
        # the diagonal scans first: they mostly end at their first step with a jump point, whose
        # table slot (prefetched) then has the long straight scans' time to arrive
        order = succ & _DIAGONALS
        rest = succ & ~_DIAGONALS
        if not order:
            order, rest = rest, np.uint32(0)
        found_mask = np.uint32(0)
        while order:
            b = _lowest(order)
            order &= order - np.uint32(1)
            if not order:
                order, rest = rest, np.uint32(0)
            if _RANKS[b] == 1:
                found, v, gv, vx, vy, vz = _jump1(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, u,
                                                  blocked, b, gu, dx, dy, dz, fcap)
            elif (_step(u, b, px, pxy) == t
                  or gu + _COST[b] + octile_cells(abs(dx + _DX[b]), abs(dy + _DY[b]), abs(dz + _DZ[b])) > fcap_diag):
                # the diagonal scan's first step, which ends most of them (its f rises over the cap
                # of 0 slack): taken here, without the call (its 20 arguments are spilled to the stack)
                found, v, gv = True, _step(u, b, px, pxy), gu + _COST[b]
                vx, vy, vz = dx + _DX[b], dy + _DY[b], dz + _DZ[b]
            elif _RANKS[b] == 2:
                found, v, gv, vx, vy, vz = _jump2(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, u, b, gu,
                                                  dx, dy, dz, fcap_diag, fcap)
            else:
                found, v, gv, vx, vy, vz = _jump3(axbits, rowbits, block_off, memo, px, py, pz, tx, ty, tz, pxy, t, u, b, gu,
                                                  dx, dy, dz, fcap_diag, fcap)
            if found:
                # relaxed after the scans, in move order (the heap's tie order does not depend on
                # the scan order): the scans never read the table, so its (cache-missing) slot is
                # prefetched now and arrives while the next scans run
                prefetch(tab, _home(tab, v))
                found_v[b] = v
                found_g[b] = gv
                found_f[b] = gv + octile_cells(abs(vx), abs(vy), abs(vz))
                found_mask |= np.uint32(1 << b)
        while found_mask:
            b = _lowest(found_mask)
            found_mask &= found_mask - np.uint32(1)
            size, count = _relax(found_v[b], found_g[b], b, u, found_f[b], tab, gen, h, size, count)
        if size > 0:  # the next pop's slot, fetched while this loop ends
            prefetch(tab, _home(tab, np.uint64(np.int64(h[2]))))
    return KernelCode.UNREACHABLE, expansions, np.inf, size, count, np.empty(0, np.int64)


#: A jump point's entry in the hash table (32 bytes).
ENTRY = np.dtype([("key", np.uint64), ("g", np.float64), ("stamp", np.uint32), ("parent", np.uint32),
                  ("inmask", np.uint32), ("done", np.uint32)], align=True)
#: slots a planner's table starts with (1 MB); it doubles (outside the kernel) when a query needs more
TABLE_START = 1 << 15


@njit
def _rehash(old, new, gen):
    """Insert this query's entries of ``old`` into the empty table ``new``."""
    for i in range(old.shape[0]):
        o = old[i]
        if o.stamp == gen:
            n = new[_slot(new, o.key, gen)]
            n.key, n.g, n.stamp, n.parent, n.inmask, n.done = o.key, o.g, o.stamp, o.parent, o.inmask, o.done


_OK, _RUNNING = int(KernelCode.OK), int(KernelCode.RUNNING)


class JPS:
    """Jump point search planner: exact A*'s optimal length on ``grid26`` with fewer heap operations.

    Parameters
    ----------
    cfg : JPSConfig, optional
        The expansion budget and the jump slack; keyword arguments build one.
    """

    name = "jps"

    def __init__(self, cfg: JPSConfig | None = None, **kw):
        self.cfg = config_or_kwargs(JPSConfig, cfg, kw)
        self._grid: VoxelGrid | None = None
        self._heap = entry_heap_new(HEAP_START)
        self._table = np.zeros(TABLE_START, ENTRY)
        self._gen = 0
        self._memo = np.zeros(MEMO_SLOTS, np.uint64)

    @classmethod
    def from_config(cls, cfg: JPSConfig) -> "JPS":
        return cls(cfg)

    def grid_args(self, grid: VoxelGrid):
        """What the kernel reads of ``grid``: its scan bitsets (built once per grid, half the
        occupancy's bytes; docs/planners.md "jps" has their cost) and extents."""
        if self._grid is not grid:
            pg = grid.padded
            bits = scan_bitsets(pg.occ.reshape(pg.pz, pg.py, pg.px))
            # flat, each axis's bitset at an offset of rowbits bits (the kernel takes no views)
            self._args = (bits.reshape(-1), 64 * bits.shape[1], pg.px, pg.py, pg.pz, row_offsets(pg.px, pg.py))
            self._grid = grid
        return self._args

    def _next_gen(self) -> int:
        """This query's stamp (restarting from 1, with the table's stamps cleared, before it would wrap)."""
        self._gen += 1
        if self._gen >= 2**32 - 1:
            self._table["stamp"] = 0
            self._gen = 1
        return self._gen

    def search(self, grid: VoxelGrid, start, goal):
        """Run the kernel; returns ``(code, expansions, cost_cells, padded_path)`` (every voxel of the path)."""
        axbits, rowbits, px, py, pz, row_off = self.grid_args(grid)
        gen = self._next_gen()
        s = start[0] + 1 + px * (start[1] + 1 + py * (start[2] + 1))
        t = goal[0] + 1 + px * (goal[1] + 1 + py * (goal[2] + 1))
        h, tab = self._heap, self._table
        max_exp, slack, slack_diag = (int(self.cfg.max_expansions), float(self.cfg.jump_slack_cells),
                                      float(self.cfg.diagonal_slack_cells))
        size = count = exp = 0
        while True:
            code, exp, cost, size, count, path = _jps_kernel(axbits, rowbits, px, py, pz, row_off, self._memo, s, t, max_exp,
                                                             slack, slack_diag, tab, gen, h, size, count, exp)
            if code != _RUNNING:
                break
            if size > h.shape[0] // 3 - 26:  # the heap: double it
                h = self._heap = entry_heap_grow(h, size, h.shape[0] // 3)
            if count > tab.shape[0] // 2 - 26:  # the table: double it, this query's entries moved over
                new = np.zeros(2 * tab.shape[0], ENTRY)
                _rehash(tab, new, gen)
                tab = self._table = new
        return code, exp, cost, (path if code == _OK else None)

    def plan(self, problem: Problem) -> PlanResult:
        t0 = time.perf_counter()
        err = problem.input_error()
        if err:
            return PlanResult(Status.INVALID_INPUT, message=err)
        if is_lattice(problem):
            return PlanResult(Status.INVALID_INPUT, message=(
                f"planner jps plans on motion.model={MOTION_MODEL} only; this problem's move set is "
                f"{problem.motion.name!r}"))
        code, exp, _cost, ppath = self.search(problem.grid, problem.start, problem.goal)
        runtime = time.perf_counter() - t0
        code = KernelCode(code)
        if code != KernelCode.OK:
            why = (f"goal {problem.goal} is not reachable from {problem.start}" if code == KernelCode.UNREACHABLE
                   else f"expansion budget {self.cfg.max_expansions} exhausted")
            return PlanResult(code.status, iterations=exp, converge_iter=exp, runtime_s=runtime, message=why)
        return finish_path(problem, problem.grid.padded.unravel(ppath), iterations=exp, converge_iter=exp,
                           runtime_s=runtime)
