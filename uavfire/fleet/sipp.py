"""Safe Interval Path Planning against the reservations (Phillips & Likhachev 2011).

The state is ``(voxel, safe interval)``: a maximal time interval in which no
other flight reserves the voxel. Reservations are few per voxel, so most voxels
have one safe interval ``(-inf, inf)``. Moves and their durations are the grid's
26 moves with eq. 9 speeds; a move ``u -> v`` taking ``tau`` may leave at any
``d`` with ``[d, d + r tau]`` inside the current interval of ``u``, ``[d + (1 - r) tau,
d + tau]`` inside a safe interval of ``v`` (``r = min(1, sqrt(3/4) / |u - v|)``, the
ends' windows) and each further cover voxel clear during its window -- exactly the
conflict rule of :mod:`uavfire.fleet.reservations`, so a SIPP flight is conflict-free
in the same sense as a resolved one. Waiting is part of the search (the UAV hovers at ``u``
until ``d``); take-off may be held on the ground at the base.

Each state keeps its earliest arrival; because a UAV may always wait, earliest
arrival dominates, and A* over these states with a consistent heuristic returns
the earliest possible arrival at the goal for this flight's priority (the goal
must be safe for ever after arrival: the UAV stays on station). Hence SIPP never
arrives later than resolve-after for the same priority order. On ``pitch_limited``
moves the yaw limit (eq. 14) restricts which move may follow a state's heading; a
state keeps one parent, so there the search is restricted (never a sharper turn,
possibly a later arrival than a heading-exact search; docs/fleet.md, "Yaw limit").

Heuristic (seconds, consistent): ``max(octile_xy * cell / v_cruise, |dz| * cell /
max(v_ascent, v_descent))`` with the horizontal octile distance; every move flies its
horizontal part at most at cruise speed and its height change at most at the faster
vertical speed (the speed envelope of eq. 8-9, :meth:`UAVSpec.segment_times_s`).

The states live in per-voxel arrays (free voxels) and records (voxels with
reservations); the per-voxel arrays are kept for the grid between searches, only
the pages searches touch mapped, and each search clears what it wrote (the comment
above :func:`_sipp_kernel`, :class:`_Buffers`; docs/fleet.md, "State layout").
"""

from __future__ import annotations

import time
import weakref

import numpy as np

from uavfire._numba import borrowed, njit, prefetch
from uavfire.grid import MOVE_REQUIRED, MOVES, VoxelGrid
from uavfire.planners.common import KernelCode, octile_cells
from uavfire.planners.heap import (entry_heap_fits, entry_heap_grow, entry_heap_new, entry_heap_pop_bottom_up,
                                  entry_heap_push)
from uavfire.planners.lattice import LatticeTables, cached_gauge, gauge_h, occupancy_bits, read_block
from uavfire.uav import UAVSpec
from uavfire.fleet.reservations import Reservations, _ball_window, _hash_slot, segment_cover

#: safe intervals kept per voxel (the state key holds the interval in 8 bits)
MAX_INTERVALS = 256
#: the kept per-voxel arrays (:class:`_Buffers`) are dropped once searches have written to
#: more than this many bytes of them, counted in chunks of CHUNK_VOXELS voxels (2 MB of ``vg``)
KEEP_BYTES = 64 << 20
_CHUNK_SHIFT = 18
CHUNK_VOXELS = 1 << _CHUNK_SHIFT
_BYTES_PER_VOXEL = 4 + 8 + 2  # vmap, vg, vmv
#: the 26 unit moves as a move set of the kernel: one block word, no covers, no vertical limits
_REQ_WORDS = np.ascontiguousarray(MOVE_REQUIRED.astype(np.uint64).reshape(-1, 1))
_DX, _DY, _DZ = (np.ascontiguousarray(MOVES[:, k], dtype=np.int64) for k in range(3))
_NO_COVER_PTR = np.zeros(len(MOVES) + 1, np.int64)
_NO_COVER = np.zeros(0, np.int64)
_NO_CWIN = np.zeros((0, 2), np.float64)
_NOT_VERTICAL = np.zeros(len(MOVES), np.bool_)
#: grid26: no yaw rule (as the lattice A*): every move may follow every move (and the start)
_ALL_SUCC = np.tile(np.arange(len(MOVES), dtype=np.int64), (len(MOVES) + 1, 1))
_ALL_NSUCC = np.full(len(MOVES) + 1, len(MOVES), np.int64)
_NO_GAUGE = np.zeros((1, 3), np.float64)
#: grid26's block read (:func:`uavfire.planners.lattice.read_block`): reach 1, rows dy fastest, then dz
#: (the bit order of :func:`uavfire.grid.block_bit`)
_ROW_DY26 = np.tile(np.arange(-1, 2, dtype=np.int64), 3)
_ROW_DZ26 = np.repeat(np.arange(-1, 2, dtype=np.int64), 3)
_EPS = 1e-6
#: the lattice's block read, compiled again to be inlined into SIPP's search loop (once an
#: expansion; called, its five arrays cost 35 words of arguments)
_read_block = njit(inline="always")(read_block.py_func)


@njit
def _sorted_insert(buf_lo, buf_hi, n, a, b):
    """Insert interval ``[a, b]`` into the ``n`` intervals of ``buf_lo, buf_hi`` sorted by lo
    (insertion sort: the lists are short; room for one more is the caller's); returns ``n + 1``."""
    i = n
    while i > 0 and buf_lo[i - 1] > a:
        buf_lo[i] = buf_lo[i - 1]
        buf_hi[i] = buf_hi[i - 1]
        i -= 1
    buf_lo[i] = a
    buf_hi[i] = b
    return n + 1


@njit
def _safe_intervals(v, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi, out_lo, out_hi):
    """Safe intervals of padded voxel ``v``, sorted; returns their count.

    Reserved intervals of other owners are sorted and merged; the safe ones are
    the gaps between them, ``-inf`` before the first and ``inf`` after the last.
    Overflow is conservative: more than ``buf_lo.size`` reservations make the
    voxel never safe; more than ``out_lo.size`` gaps drop the latest ones.
    """
    h = _hash_slot(keys, v, shift)
    if keys[h] == -1:
        out_lo[0] = -np.inf
        out_hi[0] = np.inf
        return 1
    n = 0
    node = heads[h]
    while node >= 0:
        o = own[node]
        if o < ign_lo or o > ign_hi:
            if n == buf_lo.size:
                return 0  # more reservations than the buffer: treat the voxel as never safe
            n = _sorted_insert(buf_lo, buf_hi, n, lo_s[node], hi_s[node])
        node = nxt[node]
    m = 0
    start = -np.inf
    i = 0
    while i < n:
        a = buf_lo[i]
        b = buf_hi[i]
        while i + 1 < n and buf_lo[i + 1] <= b:
            i += 1
            b = max(b, buf_hi[i])
        if a > start:
            if m == out_lo.size:
                return m  # out of interval slots: later times count as reserved (conservative)
            out_lo[m] = start
            out_hi[m] = a
            m += 1
        start = b
        i += 1
    if start < np.inf and m < out_lo.size:
        out_lo[m] = start
        out_hi[m] = np.inf
        m += 1
    return m


@njit
def _h_s(x, y, z, tx, ty, tz, hc, hv):
    """The 26-move heuristic of the module docstring, seconds."""
    az = abs(z - tz)
    return max(octile_cells(abs(x - tx), abs(y - ty), 0) * hc, az * hv)


# -- the search ---------------------------------------------------------------------------------
#
# Most voxels hold no reservation of another owner: one safe interval, (-inf, inf), one state.
# Such a *free* voxel keeps its state in per-voxel arrays, as a plain A* does: ``vg`` (earliest
# arrival) and ``vmv`` (move + 1 | parent's interval << 8; the parent voxel is the target minus
# the move). A *busy* voxel (reservations of another owner) gets one *record* per safe interval:
# 8 float64 slots, one cache line, the integer fields through an int64 view of the same buffer,
# appended when the search first reaches the voxel. ``vmap`` (uint32 per voxel) says whether the
# search has seen the voxel, whether it is busy (then the index of its first record) and whether
# its only state is closed. A voxel's safe intervals are computed once per search (when first
# seen), not once per visit. The per-voxel arrays cover the whole grid but are zero-allocated
# (``vmap``) or left uninitialised (read only where ``vmap`` says seen), so only the pages
# searches touch are mapped; they are kept between searches (:class:`_Buffers`) and the kernel
# clears ``vmap`` behind it.
#
# Most expansions have no reservation of any owner within a move's reach: the *near map* (one
# byte per 4 x 4 x 2 voxels, kept and cleared as ``vmap``) marks the cells that do, when the
# search starts, and an expansion of a free voxel in an unmarked cell runs a short move loop
# without covers, reservation marks or records (the same pushes as the general loop).
#
# A heap entry or a parent names a state as a *node*: the voxel (free) or ``_REC_NODE | record``.

#: float64 slots of a record: interval lo, interval hi, earliest arrival g, heuristic h (seconds)
_LO, _HI, _G, _H = 0, 1, 2, 3
#: int64 slots: voxel (reservation index), parent node (-1: none), move + 1 (0: none) | _CLOSED,
#: the voxel's number of safe intervals
_VOX, _PAR, _MOVE, _NINT = 4, 5, 6, 7
_REC = 8
_CLOSED = 1 << 20
#: a node that is a record (below 2**53: the heap keeps nodes in float64)
_REC_NODE = 1 << 50
#: ``vmap`` bits: seen in this search; busy (bits 0-27: its first record + 1); only state closed;
#: not seen yet but holds a reservation (of any owner: set for every key of the table when the
#: search starts, so a voxel without one is known free without probing the hash table)
_VM_SEEN = 1 << 29
_VM_BUSY = 1 << 31
_VM_CLOSED = 1 << 30
_VM_RES = 1 << 28
_VM_INDEX = (1 << 28) - 1
#: the *near map* (``near``, uint8 per cell of 4 x 4 x 2 reservation-index voxels): nonzero where a
#: voxel of the cell has a voxel holding a reservation (any owner) within a move's reach
_NEAR_SHIFT_XY = 2
_NEAR_SHIFT_Z = 1


@njit
def near_cells(rpx, rpy, rpz):
    """The near map's extent in cells (x, y, z) for a reservation index of ``rpx x rpy x rpz`` voxels."""
    return (rpx >> _NEAR_SHIFT_XY) + 1, (rpy >> _NEAR_SHIFT_XY) + 1, (rpz >> _NEAR_SHIFT_Z) + 1


@njit(inline="always")
def _near_index(v, rpx, rpy, ncx, ncy):
    """The near-map cell of voxel ``v`` (reservation index)."""
    r = v // rpx
    return (((r // rpy) >> _NEAR_SHIFT_Z) * ncy + ((r % rpy) >> _NEAR_SHIFT_XY)) * ncx + ((v % rpx) >> _NEAR_SHIFT_XY)


@njit
def _mark_near(v, near, val, rpx, rpy, ncx, ncy, ncz, bx, by, bz):
    """Set to ``val`` the near-map cells of every voxel within ``(bx, by, bz)`` cells of voxel ``v``
    (reservation index): 2 x 2 x 2 cells for a reach of (2, 2, 1) (the pitch-limited moves)."""
    px = v % rpx
    r = v // rpx
    py = r % rpy
    pz = r // rpy
    for cz in range(max(pz - bz, 0) >> _NEAR_SHIFT_Z, min((pz + bz) >> _NEAR_SHIFT_Z, ncz - 1) + 1):
        for cy in range(max(py - by, 0) >> _NEAR_SHIFT_XY, min((py + by) >> _NEAR_SHIFT_XY, ncy - 1) + 1):
            for cx in range(max(px - bx, 0) >> _NEAR_SHIFT_XY, min((px + bx) >> _NEAR_SHIFT_XY, ncx - 1) + 1):
                near[(cz * ncy + cy) * ncx + cx] = val


@njit(inline="always")
def _touch_free(v, vmap, vg, tl):
    """:func:`_touch` of a voxel without a reservation (:data:`_VM_RES` clear), the common case,
    inlined into the search loop (called, its arrays cost about 30 words of arguments each time)."""
    k = tl[0] + 1
    tl[k] = v
    tl[0] = k
    vg[v] = np.inf
    vmap[v] = _VM_SEEN
    return np.int64(_VM_SEEN)


@njit
def _touch(v, vmap, vg, tl, st, ns, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi, ilo, ihi,
           h):
    """Mark voxel ``v`` (reservation index, not seen yet) seen; returns its ``vmap`` value and ``ns``.

    Without :data:`_VM_RES` the voxel is free (no reservation at all) and the table is not read.
    ``v`` is appended to the touched list ``tl`` (``tl[0]``: its length; the caller guarantees
    room), so that the search can clear ``vmap`` behind it.

    A busy voxel (:func:`_safe_intervals` is not one interval ``(-inf, inf)``) gets one
    unvisited record (``g = inf``) per safe interval, at least one (a voxel never safe
    keeps its count, 0, in it), with heuristic ``h``. The caller guarantees capacity.
    """
    reserved = vmap[v] & _VM_RES
    _touch_free(v, vmap, vg, tl)
    if not reserved:
        return np.int64(_VM_SEEN), ns
    n = _safe_intervals(v, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi, ilo, ihi)
    if n == 1 and ilo[0] == -np.inf and ihi[0] == np.inf:
        return np.int64(_VM_SEEN), ns
    si = st.view(np.int64)
    for j in range(max(n, 1)):
        a = _REC * (ns + j)
        st[a + _LO] = ilo[j] if j < n else np.inf
        st[a + _HI] = ihi[j] if j < n else np.inf
        st[a + _G] = np.inf
        st[a + _H] = h
        si[a + _VOX] = v
        si[a + _PAR] = -1
        si[a + _MOVE] = 0
        si[a + _NINT] = n
    e = (ns + 1) | _VM_SEEN | _VM_BUSY
    vmap[v] = e
    return np.int64(e), ns + max(n, 1)


@njit(inline="always")
def _h_at(x, y, z, tx, ty, tz, hmode, hc, hv, W):
    """Heuristic at voxel ``(x, y, z)``: ``hmode`` 0: :func:`_h_s`; 1: the gauge ``W``."""
    if hmode == 0:
        return _h_s(x, y, z, tx, ty, tz, hc, hv)
    return gauge_h(tx - x, ty - y, tz - z, W, False)


@njit
def _earliest_clear(dep, dur, n, buf_lo, buf_hi):
    """Earliest ``d >= dep`` with ``[d, d + dur]`` overlapping none of the ``n`` intervals (sorted by lo)."""
    for i in range(n):
        if buf_lo[i] >= dep + dur:
            break
        if buf_hi[i] > dep:
            dep = buf_hi[i] + _EPS
    return dep


@njit(inline="always")
def _move_legal(m, vert, vert_anywhere, in_goal, in_start, uz, mdz, top_z, blocked, req, nwt):
    """Whether move ``m`` may leave the expanded voxel: a vertical move only in an exempt
    column (:func:`_sipp_kernel`), and none of its block bits blocked (the first ``nwt`` words
    of ``blocked``; 0: a free block)."""
    if vert[m] and not vert_anywhere:
        if not (in_goal or (in_start and max(uz, uz + mdz[m]) <= top_z)):
            return False
    for w in range(nwt):
        if blocked[w] & req[m, w]:
            return False
    return True


@njit
def _records_fit(st, ns, extra):
    """Whether the records ``st`` (``ns`` used) have room for ``extra`` more."""
    return ns + extra <= st.shape[0] // _REC


@njit
def _grown_records(st, ns, extra):
    """Records ``st`` (``ns`` used) with room for ``extra`` more (the same array if they fit)."""
    if _records_fit(st, ns, extra):
        return st
    cap = st.shape[0] // _REC
    while cap < ns + extra:
        cap *= 2
    st2 = np.empty(_REC * cap, np.float64)
    st2[: _REC * ns] = st[: _REC * ns]
    return st2


@njit
def _touched_fit(tl, extra):
    """Whether the touched list ``tl`` (``tl[0]`` used) has room for ``extra`` more."""
    return tl[0] + 1 + extra <= tl.shape[0]


@njit
def _grown_touched(tl, extra):
    """Touched list ``tl`` with room for ``extra`` more (the same array if they fit)."""
    if _touched_fit(tl, extra):
        return tl
    tl2 = np.empty(2 * tl.shape[0] + extra, np.int64)
    tl2[: tl[0] + 1] = tl[: tl[0] + 1]
    return tl2


@njit
def _room(st, ns, new_per_exp, tl, touches, hsize, hp, pushes):
    """Whether one more expansion fits: its new records in ``st``, its touches in ``tl``,
    its pushes in the heap ``hp``; when not, :func:`_sipp_kernel` grows them
    (:func:`_grown_records`, :func:`_grown_touched`, ``entry_heap_grow``, the same tests)."""
    return _records_fit(st, ns, new_per_exp) and _touched_fit(tl, touches) and entry_heap_fits(hp, hsize, pushes)


@njit
def _sipp_kernel(bits, rw, py, reach, row_dy, row_dz, pad, rpx, rpy, roff, mdx, mdy, mdz, req, cptr, coff, cwin,
                 rfrac, vert, vert_anywhere, succ, nsucc, sx, sy, top_z, tau, hmode, hc, hv, W, s, t, ready_s, max_exp,
                 vmap, vg, vmv, near, chunks, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi):
    """SIPP over a move set from ``s`` to ``t`` (reservation indices), on the ground at ``ready_s``.

    States are keyed by the *reservation* index (one-voxel padding, that of
    :class:`~uavfire.fleet.reservations.Reservations`); occupancy is read from the
    move set's padded bitset (border ``pad``). A move ``m`` from ``u``
    is legal when none of its block bits ``req[m]`` is blocked and, if vertical, it lies
    in the take-off column (``sx, sy``, up to layer ``top_z``) or in the goal's column
    (or ``vert_anywhere``). Its departure ``d`` must keep ``[d, d + rfrac[m] tau[m]]``
    inside the current safe interval of ``u``, ``[d + (1 - rfrac[m]) tau[m], d + tau[m]]``
    inside a safe interval of the target, and each further voxel of its cover
    (``coff[cptr[m]:cptr[m + 1]]``, reservation-index offsets) clear of reservations from
    ``d + cwin[c, 0] tau[m]`` to ``d + cwin[c, 1] tau[m]`` (:func:`end_fractions`,
    :func:`cover_windows`): the conflict rule of :mod:`uavfire.fleet.reservations`. The 26
    unit moves are the case ``pad = 1``, no covers, ``vert_anywhere``.

    This function holds the search's own arrays (records, heap, touched list), sets the
    search up and traces the path; :func:`_sipp_search` runs the loop on them and
    returns when one of them might not hold the next expansion (``RUNNING``) and they
    are grown here (growing moves no state: the search is the same).

    Parameters
    ----------
    bits : uint64[:], rw, py : int
        Padded occupancy bitset (border ``pad``), its words per row and its padded y extent
        (:func:`uavfire.planners.lattice.occupancy_bits`).
    reach, row_dy, row_dz
        The block read around a voxel (:func:`uavfire.planners.lattice.read_block`).
    roff : int64[nm]
        Move offsets in the reservation index.
    mdx, mdy, mdz : int64[nm]
        The moves' components (cells).
    req : uint64[nm, nw]
        Block bits each move needs free (:meth:`uavfire.motion.MoveSet.block_bit` order).
    succ : int64[nm + 1, nm], nsucc : int64[nm + 1]
        The moves that may follow move ``k``, in move order: ``succ[k, :nsucc[k]]``
        (:meth:`uavfire.planners.lattice.LatticeTables.successors`): the horizontal turn
        between them is within the yaw limit (eq. 14); row ``nm``: every move (no heading
        yet). ``k`` is the state's last non-vertical move (a vertical move carries no
        heading, as in :func:`uavfire.validity.turns_deg`, which skips vertical segments);
        a state keeps one parent, so with a limit the search is restricted, not exact in
        (voxel, interval, heading) space (as the lattice A*'s).
    tau : float64[nm]
        Duration of each move (eq. 8-9).
    hmode, hc, hv, W
        Heuristic (seconds, consistent): 0: the 26-move bound of the module docstring
        (``hc = cell / v_cruise``, ``hv = cell / max(v_ascent, v_descent)``); 1: the
        relaxed-lattice time bound ``max_k W[k] . offset``
        (:func:`uavfire.planners.lattice.gauge`).
    max_exp : int
        Expansion budget.
    vmap : uint32[:]
        Zeros, one per reservation-index voxel (see the comment above the kernel).
    vg : float64[:], vmv : uint16[:]
        One per reservation-index voxel, uninitialised: a free voxel's state.
    near : uint8[:]
        Zeros, the near map (:func:`near_cells`): set here around the reservations, cleared
        before returning.
    chunks : uint8[:]
        One per :data:`CHUNK_VOXELS` voxels: set where this search wrote (:class:`_Buffers`).
    keys .. shift : reservation arrays (:class:`~uavfire.fleet.reservations.Reservations`)
    ign_lo, ign_hi : int
        Owner range to ignore (this flight's own).

    Returns
    -------
    code, expansions, path (reservation indices), arrival_s, move
    """
    nm = roff.shape[0]
    nw = req.shape[1]
    # at most this many records are created in one expansion (targets and cover voxels),
    # this many voxels touched and this many heap entries pushed
    new_per_exp = (nm + cptr[nm]) * MAX_INTERVALS
    touches = nm + cptr[nm]
    pushes = nm * MAX_INTERVALS
    cap = 1 << 12
    st = np.empty(_REC * cap, np.float64)
    si = st.view(np.int64)
    ns = 0
    hp = entry_heap_new(4096)  # (f, arrival, node), ties to the later arrival (uavfire.planners.heap)
    hsize = 0
    buf_lo = np.empty(1024, np.float64)
    buf_hi = np.empty(1024, np.float64)
    cov_lo = np.empty(4096, np.float64)
    cov_hi = np.empty(4096, np.float64)
    ilo = np.empty(MAX_INTERVALS, np.float64)
    ihi = np.empty(MAX_INTERVALS, np.float64)
    blocked = np.zeros(nw, np.uint64)

    # the voxels this search touches, to clear vmap behind it (the caller keeps the arrays)
    tl = np.empty(1 << 14, np.int64)
    tl[0] = 0
    # mark the voxels that hold a reservation (vmap is zero) and the near map's cells around them:
    # one pass over the table's keys. A move and its cover stay within the moves' bounding box
    # (segment_cover's candidates lie in the segment's box), so an expansion whose cell is clear
    # has no reservation on any move it may make.
    ncx, ncy, ncz = near_cells(rpx, rpy, vmap.size // (rpx * rpy))
    bx = np.max(np.abs(mdx))
    by = np.max(np.abs(mdy))
    bz = np.max(np.abs(mdz))
    for i in range(keys.size):
        if keys[i] != -1:
            vmap[keys[i]] = _VM_RES
            _mark_near(keys[i], near, 1, rpx, rpy, ncx, ncy, ncz, bx, by, bz)

    tx = t % rpx - 1
    r = t // rpx
    ty = r % rpy - 1
    tz = r // rpy - 1

    # ground hold: the UAV may take off into any safe interval of the base voxel
    x0 = s % rpx - 1
    r = s // rpx
    e, ns = _touch(s, vmap, vg, tl, st, ns, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi,
                   ilo, ihi, _h_at(x0, r % rpy - 1, r // rpy - 1, tx, ty, tz, hmode, hc, hv, W))
    h0 = _h_at(x0, r % rpy - 1, r // rpy - 1, tx, ty, tz, hmode, hc, hv, W)
    if e & _VM_BUSY:
        k0 = (e & _VM_INDEX) - 1
        for i in range(si[_REC * k0 + _NINT]):
            a = _REC * (k0 + i)
            if st[a + _HI] <= ready_s:
                continue
            g0 = max(ready_s, st[a + _LO] + _EPS)
            st[a + _G] = g0
            hp = entry_heap_grow(hp, hsize, 1)
            hsize = entry_heap_push(hp, hsize, np.uint64(_REC_NODE | (k0 + i)), g0 + h0, g0)
    else:
        g0 = max(ready_s, -np.inf + _EPS)
        vg[s] = g0
        vmv[s] = 0
        hsize = entry_heap_push(hp, hsize, np.uint64(s), g0 + h0, g0)

    expansions = 0
    while True:
        code, goal, hsize, ns, expansions = _sipp_search(
            bits, rw, py, reach, row_dy, row_dz, pad, rpx, rpy, roff, mdx, mdy, mdz, req, cptr, coff, cwin, rfrac,
            vert, vert_anywhere, succ, nsucc, sx, sy, top_z, tau, hmode, hc, hv, W, t, tx, ty, tz, max_exp, vmap, vg,
            vmv, near, ncx, ncy, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, st, hp, tl, blocked,
            buf_lo, buf_hi, cov_lo, cov_hi, ilo, ihi, new_per_exp, touches, pushes, hsize, ns, expansions)
        if code != KernelCode.RUNNING:
            break
        # room for the next expansion's new records, touches and pushes
        st = _grown_records(st, ns, new_per_exp)
        si = st.view(np.int64)
        tl = _grown_touched(tl, touches)
        hp = entry_heap_grow(hp, hsize, pushes)
    if code != KernelCode.OK:
        _clear(vmap, near, tl, keys, chunks, rpx, rpy, ncx, ncy, ncz, bx, by, bz)
        return code, expansions, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
    # trace back from the goal's node
    n = 0
    q = goal
    while q >= 0:
        n += 1
        q = _parent(q, vmap, vmv, si, roff)
    pv = np.empty(n, np.int64)
    pa = np.empty(n, np.float64)
    pm = np.empty(n, np.int64)
    q = goal
    for i in range(n - 1, -1, -1):
        if q & _REC_NODE:
            a = _REC * (q - _REC_NODE)
            pv[i] = si[a + _VOX]
            pa[i] = st[a + _G]
        else:
            pv[i] = q
            pa[i] = vg[q]
        pm[i] = _node_move(q, vmv, si)
        q = _parent(q, vmap, vmv, si, roff)
    _clear(vmap, near, tl, keys, chunks, rpx, rpy, ncx, ncy, ncz, bx, by, bz)
    return KernelCode.OK, expansions, pv, pa, pm


@njit
def _sipp_search(bits, rw, py, reach, row_dy, row_dz, pad, rpx, rpy, roff, mdx, mdy, mdz, req, cptr, coff, cwin,
                 rfrac, vert, vert_anywhere, succ, nsucc, sx, sy, top_z, tau, hmode, hc, hv, W, t, tx, ty, tz, max_exp,
                 vmap, vg, vmv, near, ncx, ncy, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, st, hp, tl,
                 blocked, buf_lo, buf_hi, cov_lo, cov_hi, ilo, ihi, new_per_exp, touches, pushes, hsize, ns,
                 expansions):
    """The search loop of :func:`_sipp_kernel` (its arguments), on borrowed views (:func:`uavfire._numba.borrowed`)
    of every array, so that the helpers it calls count no references; it allocates nothing.

    Returns ``code, goal node, hsize, ns, expansions``: ``OK`` (the goal's node), ``UNREACHABLE``,
    ``BUDGET``, or ``RUNNING`` when the next expansion might not fit in ``st``, ``tl`` or
    ``hp`` (checked before each pop): the caller grows them and calls again with the
    returned counts.
    """
    bits = borrowed(bits)
    row_dy = borrowed(row_dy)
    row_dz = borrowed(row_dz)
    roff = borrowed(roff)
    mdx = borrowed(mdx)
    mdy = borrowed(mdy)
    mdz = borrowed(mdz)
    req = borrowed(req)
    cptr = borrowed(cptr)
    coff = borrowed(coff)
    cwin = borrowed(cwin)
    rfrac = borrowed(rfrac)
    vert = borrowed(vert)
    succ = borrowed(succ)
    nsucc = borrowed(nsucc)
    tau = borrowed(tau)
    W = borrowed(W)
    vmap = borrowed(vmap)
    vg = borrowed(vg)
    vmv = borrowed(vmv)
    near = borrowed(near)
    keys = borrowed(keys)
    heads = borrowed(heads)
    nxt = borrowed(nxt)
    lo_s = borrowed(lo_s)
    hi_s = borrowed(hi_s)
    own = borrowed(own)
    st = borrowed(st)
    si = st.view(np.int64)
    hp = borrowed(hp)
    tl = borrowed(tl)
    blocked = borrowed(blocked)
    buf_lo = borrowed(buf_lo)
    buf_hi = borrowed(buf_hi)
    cov_lo = borrowed(cov_lo)
    cov_hi = borrowed(cov_hi)
    ilo = borrowed(ilo)
    ihi = borrowed(ihi)
    nm = roff.shape[0]
    nw = req.shape[1]
    while hsize > 0:
        if not _room(st, ns, new_per_exp, tl, touches, hsize, hp, pushes):
            return KernelCode.RUNNING, np.int64(-1), hsize, ns, expansions
        top, _f, gu, hsize = entry_heap_pop_bottom_up(hp, hsize)
        node = np.int64(top)
        if node & _REC_NODE:
            a = _REC * (node - _REC_NODE)
            if si[a + _MOVE] >= _CLOSED or gu > st[a + _G]:
                continue  # a stale heap entry (lazy deletion)
            si[a + _MOVE] += _CLOSED
            u = si[a + _VOX]
            end_u = st[a + _HI]
            uj = node - _REC_NODE - ((np.int64(vmap[u]) & _VM_INDEX) - 1)  # its interval
            if si[a + _NINT] == 1:
                vmap[u] |= _VM_CLOSED
        else:
            u = node
            if np.int64(vmap[u]) & _VM_CLOSED or gu > vg[u]:
                continue
            vmap[u] |= _VM_CLOSED
            end_u = np.inf
            uj = 0
        expansions += 1
        if u == t and end_u == np.inf:
            return KernelCode.OK, node, hsize, ns, expansions
        hm = _heading_move(node, vmap, vmv, si, roff, vert)
        if hm < 0:
            hm = nm
        if expansions >= max_exp:
            return KernelCode.BUDGET, np.int64(-1), hsize, ns, expansions
        # the targets' per-voxel state, asked for at once: the moves' loop reads it one
        # target after the other, each read a likely cache miss (a uint32 and a float64 per voxel)
        for k in range(nsucc[hm]):
            wv = u + roff[succ[hm, k]]
            prefetch(vmap, wv)
            prefetch(vg, wv)
        ux = u % rpx - 1
        r = u // rpx
        uy = r % rpy - 1
        uz = r // rpy - 1
        any_blocked = _read_block(bits, rw, ux + pad, uy + pad, uz + pad, py, reach, row_dy, row_dz, blocked)
        nwt = nw if any_blocked else 0  # a free block: no move's sweep to test
        in_start = ux == sx and uy == sy
        in_goal = ux == tx and uy == ty
        if not (node & _REC_NODE) and not near[_near_index(u, rpx, rpy, ncx, ncy)]:
            # no reservation of any owner within a move's reach of u, which is free: every target
            # and cover voxel is free, each move's window is (gu, inf), so the loop below
            # reduces to this one (the same pushes): no cover voxels read, no reservation or
            # busy branches (71 % of the bench legs' expansions)
            for k in range(nsucc[hm]):
                m = succ[hm, k]
                if not _move_legal(m, vert, vert_anywhere, in_goal, in_start, uz, mdz, top_z, blocked, req, nwt):
                    continue
                wv = u + roff[m]
                e = np.int64(vmap[wv])
                if e & _VM_CLOSED:
                    continue
                if not (e & _VM_SEEN):
                    _touch_free(wv, vmap, vg, tl)
                arr = gu + tau[m]
                if arr >= vg[wv]:
                    continue
                vg[wv] = arr
                vmv[wv] = m + 1
                hw = _h_at(ux + mdx[m], uy + mdy[m], uz + mdz[m], tx, ty, tz, hmode, hc, hv, W)
                hsize = entry_heap_push(hp, hsize, np.uint64(wv), arr + hw, arr)
            continue
        for k in range(nsucc[hm]):  # eq. 14: only the turns the yaw limit allows
            m = succ[hm, k]
            if not _move_legal(m, vert, vert_anywhere, in_goal, in_start, uz, mdz, top_z, blocked, req, nwt):
                continue
            dur = tau[m]
            # u is held until the move is more than sqrt(3)/2 cells from it (reservations' windows):
            # leave before its interval closes by then
            latest = end_u - rfrac[m] * dur - _EPS
            if latest < gu:
                continue
            wv = u + roff[m]
            e = np.int64(vmap[wv])
            if e & _VM_CLOSED:
                continue  # its only state is closed: nothing to improve
            # the rest of the move's cover: most voxels have no reservation of another owner;
            # only when one does are the reservations gathered
            busy = False
            for c in range(cptr[m], cptr[m + 1]):
                v = u + coff[c]
                ec = np.int64(vmap[v])
                if not (ec & _VM_SEEN):
                    if not (ec & _VM_RES):
                        continue  # no reservation at all: free, and nothing to remember
                    r = v // rpx
                    hc_v = _h_at(v % rpx - 1, r % rpy - 1, r // rpy - 1, tx, ty, tz, hmode, hc, hv, W)
                    ec, ns = _touch(v, vmap, vg, tl, st, ns, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi,
                                    buf_lo, buf_hi, ilo, ihi, hc_v)
                if ec & _VM_BUSY:
                    busy = True
            nc = 0
            if busy:
                # reservations on the cover (sorted by lo)
                for c in range(cptr[m], cptr[m + 1]):
                    v = u + coff[c]
                    h = _hash_slot(keys, v, shift)
                    if keys[h] == -1:
                        continue
                    rn = heads[h]
                    while rn >= 0:
                        o = own[rn]
                        # as the departures it blocks: the cover voxel is checked from
                        # dep + cwin[c, 0] dur to dep + cwin[c, 1] dur (its window)
                        if (o < ign_lo or o > ign_hi) and hi_s[rn] - cwin[c, 0] * dur > gu:
                            if nc == cov_lo.size:
                                nc = -1
                                break
                            nc = _sorted_insert(cov_lo, cov_hi, nc, lo_s[rn] - cwin[c, 1] * dur,
                                                hi_s[rn] - cwin[c, 0] * dur)
                        rn = nxt[rn]
                    if nc < 0:
                        break
                if nc < 0:
                    continue  # more reservations than the buffer: treat the move as blocked (conservative)
            if not (e & _VM_SEEN):  # first sight of this voxel in this search
                if e & _VM_RES:
                    hq = _h_at(ux + mdx[m], uy + mdy[m], uz + mdz[m], tx, ty, tz, hmode, hc, hv, W)
                    e, ns = _touch(wv, vmap, vg, tl, st, ns, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo,
                                   ign_hi, buf_lo, buf_hi, ilo, ihi, hq)
                else:
                    e = _touch_free(wv, vmap, vg, tl)
            if not (e & _VM_BUSY):
                # one safe interval, (-inf, inf): the loop below with dep = max(gu, -inf + eps)
                dep = gu
                if nc > 0:
                    dep = _earliest_clear(dep, 0.0, nc, cov_lo, cov_hi)
                if dep > latest:
                    continue
                arr = dep + dur
                if arr >= vg[wv]:
                    continue
                vg[wv] = arr
                vmv[wv] = (m + 1) | (uj << 8)
                hw = _h_at(ux + mdx[m], uy + mdy[m], uz + mdz[m], tx, ty, tz, hmode, hc, hv, W)
                hsize = entry_heap_push(hp, hsize, np.uint64(wv), arr + hw, arr)
                continue
            q0 = (e & _VM_INDEX) - 1
            for j in range(si[_REC * q0 + _NINT]):
                q = q0 + j
                aq = _REC * q
                # the target is checked from dep + (1 - rfrac) dur on: that must be inside its interval
                dep = max(gu, st[aq + _LO] + _EPS - (1.0 - rfrac[m]) * dur)
                if nc > 0:
                    dep = _earliest_clear(dep, 0.0, nc, cov_lo, cov_hi)
                if dep > latest:
                    break  # intervals are sorted and dep only grows with them: later ones start later still
                arr = dep + dur
                if arr > st[aq + _HI] - _EPS:
                    continue
                if arr >= st[aq + _G] or si[aq + _MOVE] >= _CLOSED:
                    continue
                st[aq + _G] = arr
                si[aq + _PAR] = node
                si[aq + _MOVE] = m + 1
                hsize = entry_heap_push(hp, hsize, np.uint64(_REC_NODE | q), arr + st[aq + _H], arr)
    return KernelCode.UNREACHABLE, np.int64(-1), hsize, ns, expansions


@njit
def _clear(vmap, near, tl, keys, chunks, rpx, rpy, ncx, ncy, ncz, bx, by, bz):
    """Zero what the search wrote in ``vmap``: its touched voxels and the reservation marks, and
    the near map's cells; flag the chunks of :data:`CHUNK_VOXELS` voxels they lie in (``chunks``)."""
    for i in range(1, tl[0] + 1):
        v = tl[i]
        vmap[v] = 0
        chunks[v >> _CHUNK_SHIFT] = 1
    for i in range(keys.size):
        v = keys[i]
        if v != -1:
            vmap[v] = 0
            chunks[v >> _CHUNK_SHIFT] = 1
            _mark_near(v, near, 0, rpx, rpy, ncx, ncy, ncz, bx, by, bz)


@njit
def _node_move(q, vmv, si):
    """The move that reached node ``q`` (-1: a start state)."""
    if q & _REC_NODE:
        return (si[_REC * (q - _REC_NODE) + _MOVE] & (_CLOSED - 1)) - 1
    return np.int64(vmv[q] & 255) - 1


@njit(inline="always")
def _heading_move(q, vmap, vmv, si, roff, vert):
    """The last non-vertical move on the way to node ``q`` (-1: none yet), its heading.

    Vertical moves are few (exempt columns), so the walk back over them is short.
    """
    m = _node_move(q, vmv, si)
    while m >= 0 and vert[m]:
        q = _parent(q, vmap, vmv, si, roff)
        m = _node_move(q, vmv, si)
    return m


@njit
def _parent(q, vmap, vmv, si, roff):
    """The parent node of node ``q`` (-1 for a start state)."""
    if q & _REC_NODE:
        return si[_REC * (q - _REC_NODE) + _PAR]
    mv = np.int64(vmv[q])
    m = (mv & 255) - 1
    if m < 0:
        return np.int64(-1)
    p = q - roff[m]
    e = np.int64(vmap[p])
    if e & _VM_BUSY:
        return _REC_NODE | ((e & _VM_INDEX) - 1 + (mv >> 8))
    return p


def end_fractions(moves) -> np.ndarray:
    """Per move ``d``, the fraction ``r = min(1, sqrt(3/4) / |d|)`` of its duration during which
    each end voxel is checked (the start's first, the target's last; the windows of
    :mod:`uavfire.fleet.reservations`)."""
    ll = np.sum(np.asarray(moves, dtype=np.float64) ** 2, axis=1)
    return np.ascontiguousarray(np.minimum(1.0, np.sqrt(0.75 / ll)))


def cover_windows(moves, covers) -> np.ndarray:
    """The windows of the further cover voxels of each move, as fractions ``(s0, s1)`` of its
    duration (k, 2), in the order of the covers' concatenation: the chord of the move inside
    the ball of radius ``sqrt(3)/2`` cells around the voxel's centre (as
    the further voxels' branch of :func:`uavfire.fleet.reservations._cover_window`)."""
    out = []
    for d, cov in zip(np.asarray(moves, dtype=np.float64), covers):
        ll = float(d @ d)
        for c in np.asarray(cov, dtype=np.float64).reshape(-1, 3):
            # the query side's own rule over a unit span (its Python form: no compile for a table)
            out.append(_ball_window.py_func(0.0, 0.0, 0.0, *map(float, d), ll, *map(float, c), 0.75, 0.0, 1.0))
    return np.ascontiguousarray(np.array(out, np.float64).reshape(-1, 2))


#: the 26 moves' end fractions (the grid26 search's; a lattice's are in its tables)
_RFRAC26 = end_fractions(MOVES)


def move_durations_s(cell_m: float, uav: UAVSpec) -> np.ndarray:
    """Duration of each of the 26 moves (eq. 8-9, the speed envelope of :meth:`UAVSpec.segment_times_s`)."""
    return uav.move_times_s(MOVES.astype(np.float64) * cell_m)


class _LatticeTables:
    """The SIPP kernel's view of one (grid, move set), built once and kept on the grid's cache."""

    def __init__(self, grid: VoxelGrid, ms):
        rpx, rpy = grid.nx + 2, grid.ny + 2
        m = ms.moves
        self.roff = np.ascontiguousarray(m[:, 0] + rpx * (m[:, 1] + rpy * m[:, 2]), dtype=np.int64)
        self.mdx, self.mdy, self.mdz = (np.ascontiguousarray(m[:, k], dtype=np.int64) for k in range(3))
        self.req = ms.required_words()
        covers = [segment_cover(tuple(int(c) for c in d)) for d in m]
        self.cptr = np.concatenate([[0], np.cumsum([len(c) for c in covers])]).astype(np.int64)
        allc = np.vstack(covers) if self.cptr[-1] else np.zeros((0, 3), np.int64)
        self.coff = np.ascontiguousarray(allc[:, 0] + rpx * (allc[:, 1] + rpy * allc[:, 2]), dtype=np.int64)
        self.cwin = cover_windows(m, covers)
        self.rfrac = end_fractions(m)
        self.vert = np.ascontiguousarray(ms.vertical)
        # its turn tables (eq. 14) and the block read on the occupancy bitset: the lattice A*'s own
        self.lattice = LatticeTables(grid, ms)


def _lattice_tables(grid: VoxelGrid, ms) -> _LatticeTables:
    cache = grid.__dict__.setdefault("_sipp_tables", {})
    key = id(ms)
    if key not in cache or cache[key][0] is not ms:
        cache[key] = (ms, _LatticeTables(grid, ms))
    return cache[key][1]


class _Buffers:
    """The kernel's per-voxel arrays for one grid, kept between searches (while the grid lives).

    ``vmap`` and ``near`` (the near map, one byte per 4 x 4 x 2 voxels) are all zero
    between searches: the kernel clears what it wrote before it returns; ``vg`` and
    ``vmv`` are read only where ``vmap`` says seen. The arrays are
    allocated zero-filled or uninitialised, so only the pages searches touch are ever
    mapped. Why kept: allocated per search, each search paid the kernel's zeroing of every
    page it touched (2 MB pages: about 20 a leg on the bench legs), measured 15-20 % of
    the SIPP time there. Kept only while searches have written to at most
    :data:`KEEP_BYTES` of them (counted in chunks of :data:`CHUNK_VOXELS` voxels, an upper
    bound of what is mapped): fires all over a city would otherwise map the arrays
    everywhere (measured: the large city's SIPP jobs peaked at 1.7-2.1 GB RSS instead of
    1.1-1.5 GB).
    """

    def __init__(self, grid: VoxelGrid):
        n_vox = (grid.nx + 2) * (grid.ny + 2) * (grid.nz + 2)  # the reservation index
        self.vmap = np.zeros(n_vox, np.uint32)
        self.vg = np.empty(n_vox, np.float64)
        self.vmv = np.empty(n_vox, np.uint16)
        self.near = np.zeros(int(np.prod(near_cells(grid.nx + 2, grid.ny + 2, grid.nz + 2))), np.uint8)
        self.chunks = np.zeros(n_vox // CHUNK_VOXELS + 1, np.uint8)
        self.dirty = False


#: per grid (identity-keyed, VoxelGrid has eq=False), not on the grid: a grid sent to a worker
#: process must not carry them
_BUFFERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _buffers(grid: VoxelGrid) -> _Buffers:
    buf = _BUFFERS.get(grid)
    if buf is None:
        buf = _BUFFERS[grid] = _Buffers(grid)
    elif buf.dirty:  # a search that did not return (an exception): clear it all
        buf.vmap[:] = 0
        buf.near[:] = 0
        buf.dirty = False
    return buf


def lattice_durations_s(cell_m: float, uav: UAVSpec, ms) -> np.ndarray:
    """Duration of each move of a move set (eq. 8-9, the speed envelope of :meth:`UAVSpec.segment_times_s`)."""
    return uav.move_times_s(ms.moves.astype(np.float64) * cell_m)


def sipp_plan(grid: VoxelGrid, start, goal, uav: UAVSpec, res: Reservations, owner: int, ready_s: float,
              max_expansions: int = 50_000_000, motion=None, takeoff_top_z: int | None = None):
    """Earliest-arrival flight from ``start`` to ``goal`` against ``res``.

    ``motion`` (a :class:`~uavfire.motion.MoveSet`): a ``pitch_limited`` set is
    searched with its moves, sweeps and exempt vertical
    columns, ``takeoff_top_z`` the top of the take-off column), and every turn kept
    within ``uav.max_yaw_deg`` (eq. 14, as the lattice A* does); None or ``grid26``:
    the 26 unit moves, no yaw rule.

    Returns
    -------
    code : KernelCode
        ``OK``, ``UNREACHABLE`` or ``BUDGET`` (the expansion budget is exhausted).
    expansions : int
    tp : TimedPath or None
        Waypoints with waits: ``wait_s[0]`` is the ground hold.
    runtime_s : float
    """
    t0 = time.perf_counter()
    rpx, rpy = grid.nx + 2, grid.ny + 2
    rindex = lambda v: (int(v[0]) + 1) + rpx * ((int(v[1]) + 1) + rpy * (int(v[2]) + 1))  # noqa: E731
    if motion is not None and motion.name != "grid26":
        tb = _lattice_tables(grid, motion)
        lt = tb.lattice
        tau = lattice_durations_s(grid.cell_m, uav, motion)
        W = cached_gauge(motion, tau, False)
        top = grid.nz if takeoff_top_z is None else int(takeoff_top_z)
        tables = (lt.bits, lt.rw, lt.py, motion.reach, lt.row_dy, lt.row_dz, lt.pad, rpx, rpy, tb.roff, tb.mdx, tb.mdy,
                  tb.mdz, tb.req, tb.cptr, tb.coff, tb.cwin, tb.rfrac, tb.vert, bool(motion.vertical_anywhere),
                  *lt.successors(uav.max_yaw_deg), int(start[0]), int(start[1]), top, tau, 1, 0.0, 0.0, W)
    else:
        bits, rw = occupancy_bits(grid, 1)  # border 1: its flat index is the reservation index
        tau = move_durations_s(grid.cell_m, uav)
        hc = grid.cell_m / uav.cruise_mps
        hv = grid.cell_m / max(uav.ascent_mps, uav.descent_mps)
        roff = np.ascontiguousarray(_DX + rpx * (_DY + rpy * _DZ))
        tables = (bits, rw, rpy, 1, _ROW_DY26, _ROW_DZ26, 1, rpx, rpy, roff, _DX, _DY, _DZ, _REQ_WORDS, _NO_COVER_PTR,
                  _NO_COVER, _NO_CWIN, _RFRAC26, _NOT_VERTICAL, True, _ALL_SUCC, _ALL_NSUCC, int(start[0]),
                  int(start[1]), grid.nz, tau, 0, hc, hv, _NO_GAUGE)
    buf = _buffers(grid)
    buf.dirty = True  # until the kernel returns (it clears vmap behind it)
    code, exp, pv, pa, pm = _sipp_kernel(
        *tables, rindex(start), rindex(goal), float(ready_s), int(max_expansions), buf.vmap, buf.vg, buf.vmv, buf.near,
        buf.chunks,
        res.keys, res.heads, res.nxt, res.lo_s, res.hi_s, res.owner, res.shift, int(owner), int(owner),
    )
    buf.dirty = False
    if int(buf.chunks.sum()) * CHUNK_VOXELS * _BYTES_PER_VOXEL > KEEP_BYTES:
        del _BUFFERS[grid]  # searches have mapped enough of them: the next one starts afresh
    code = KernelCode(code)
    tp = None
    if code == KernelCode.OK:
        r = pv // rpx
        vox = np.stack([pv % rpx - 1, r % rpy - 1, r // rpy - 1], axis=1)
        tp = _timed(vox, pa, pm, tau, ready_s)
    return code, int(exp), tp, time.perf_counter() - t0


def _timed(vox, pa, pm, tau, ready_s):
    """The kernel's path and arrivals as a :class:`TimedPath` (waits from arrival - duration)."""
    from uavfire.fleet.deconflict import TimedPath

    n = len(vox)
    wait = np.zeros(n)
    # departure from waypoint k = arrival at k+1 minus the move's duration
    dep = pa[1:] - tau[pm[1:]] if n > 1 else np.zeros(0)
    wait[0] = max(0.0, (dep[0] if n > 1 else pa[0]) - ready_s)
    if n > 2:
        wait[1:-1] = np.maximum(dep[1:] - pa[1:-1], 0.0)
    wait[wait < 1e-9] = 0.0  # float noise of arrival - duration, not a wait
    return TimedPath(vox, wait, float(ready_s))
