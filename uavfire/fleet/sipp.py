"""Safe Interval Path Planning against the reservations (Phillips & Likhachev 2011).

The state is ``(voxel, safe interval)``: a maximal time interval in which no
other flight reserves the voxel. Reservations are few per voxel, so most voxels
have one safe interval ``(-inf, inf)``. Moves and their durations are the grid's
26 moves with eq. 9 speeds; a move ``u -> v`` taking ``tau`` may leave at any
``d`` with ``[d, d + tau]`` inside the current interval of ``u`` and inside a safe
interval of ``v`` -- exactly the conflict rule of
:mod:`uavfire.fleet.reservations`, so a SIPP flight is conflict-free in the same
sense as a resolved one. Waiting is part of the search (the UAV hovers at ``u``
until ``d``); take-off may be held on the ground at the base.

Each state keeps its earliest arrival; because a UAV may always wait, earliest
arrival dominates, and A* over these states with a consistent heuristic returns
the earliest possible arrival at the goal for this flight's priority (the goal
must be safe for ever after arrival: the UAV stays on station). Hence SIPP never
arrives later than resolve-after for the same priority order.

Heuristic (seconds, consistent): ``max(octile * cell / v_cruise, |dz| * cell /
max(v_ascent, v_descent))``; every move costs at least its length over the
cruise speed, and a move that changes z by one layer at least one cell over the
faster vertical speed.

The visited set is a hash from ``voxel * 256 + interval`` to the state's slot,
grown inside the kernel, so memory follows the search, not the grid.
"""

from __future__ import annotations

import math
import time

import numpy as np

from uavfire._numba import njit
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, VoxelGrid
from uavfire.planners.common import KernelCode, octile_cells
from uavfire.planners.heap import heap_new, heap_pop, heap_push, heap_reserve
from uavfire.planners.lattice import cached_gauge, gauge_h
from uavfire.uav import UAVSpec
from uavfire.fleet.reservations import Reservations, _hash_slot, segment_cover

#: safe intervals kept per voxel (the state key holds the interval in 8 bits)
MAX_INTERVALS = 256
_REQ = MOVE_REQUIRED.copy()
_DX, _DY, _DZ = (np.ascontiguousarray(MOVES[:, k]) for k in range(3))
_EPS = 1e-6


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
            # insertion sort by lo: lists are short
            a = lo_s[node]
            b = hi_s[node]
            i = n
            while i > 0 and buf_lo[i - 1] > a:
                buf_lo[i] = buf_lo[i - 1]
                buf_hi[i] = buf_hi[i - 1]
                i -= 1
            buf_lo[i] = a
            buf_hi[i] = b
            n += 1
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
    return max(octile_cells(abs(x - tx), abs(y - ty), az) * hc, az * hv)


@njit
def _grow_states(skey, sg, send, spar, smove, sclosed, cap, sshift, ncap, hn, hsize, slot):
    """Rehash the visited states into ``ncap`` slots; remaps the heap and ``slot`` in place of the old ones."""
    nshift = sshift - int(math.log2(ncap // cap))
    k2 = np.full(ncap, -1, np.int64)
    g2 = np.empty(ncap, np.float64)
    e2 = np.empty(ncap, np.float64)
    p2 = np.empty(ncap, np.int64)
    m2 = np.empty(ncap, np.int64)
    c2 = np.zeros(ncap, np.uint8)
    remap = np.full(cap, -1, np.int64)
    for q in range(cap):
        if skey[q] != -1:
            z = _hash_slot(k2, skey[q], nshift)
            k2[z] = skey[q]
            g2[z] = sg[q]
            e2[z] = send[q]
            m2[z] = smove[q]
            c2[z] = sclosed[q]
            remap[q] = z
    for q in range(cap):
        if skey[q] != -1:
            p2[remap[q]] = remap[spar[q]] if spar[q] >= 0 else -1
    for q in range(hsize):
        hn[q] = np.uint64(remap[np.int64(hn[q])])
    return k2, g2, e2, p2, m2, c2, nshift, remap[slot]


@njit
def _sipp_kernel(occ, px, py, offsets, block_off, tau, s, t, ready_s, max_exp, hc, hv,
                 keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi):
    """SIPP from padded index ``s`` (on the ground at ``ready_s``) to ``t``.

    Parameters
    ----------
    occ : uint8[:]
        Padded occupancy (nonzero = blocked).
    px, py : int
        Padded extents.
    offsets : int64[26], block_off : int64[27]
        Move and 3x3x3 block offsets (:class:`~uavfire.grid.PaddedGrid`).
    tau : float64[26]
        Duration of each move (eq. 8-9).
    s, t : int
    ready_s : float
        Earliest take-off.
    max_exp : int
        Expansion budget.
    hc, hv : float
        Heuristic factors: ``cell / v_cruise`` and ``cell / max(v_ascent, v_descent)``.
    keys .. shift : reservation arrays (:class:`~uavfire.fleet.reservations.Reservations`)
    ign_lo, ign_hi : int
        Owner range to ignore (this flight's own).

    Returns
    -------
    status, expansions, path_vox (int64[:]), path_arrival_s (float64[:]), path_move (int64[:])
    """
    cap = 1 << 16
    skey = np.full(cap, -1, np.int64)
    sg = np.empty(cap, np.float64)
    send = np.empty(cap, np.float64)
    spar = np.empty(cap, np.int64)
    smove = np.empty(cap, np.int64)
    sclosed = np.zeros(cap, np.uint8)
    sshift = 64 - 16
    nstates = 0
    hn, hk = heap_new(4096)  # (f, arrival, slot), ties to the later arrival (uavfire.planners.heap)
    hsize = 0
    buf_lo = np.empty(1024, np.float64)
    buf_hi = np.empty(1024, np.float64)
    ilo = np.empty(MAX_INTERVALS, np.float64)
    ihi = np.empty(MAX_INTERVALS, np.float64)
    jlo = np.empty(MAX_INTERVALS, np.float64)
    jhi = np.empty(MAX_INTERVALS, np.float64)

    tx = t % px
    r = t // px
    ty = r % py
    tz = r // py

    # ground hold: the UAV may take off into any safe interval of the base voxel
    ni = _safe_intervals(s, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi, ilo, ihi)
    sx = s % px
    r = s // px
    h0 = _h_s(sx, r % py, r // py, tx, ty, tz, hc, hv)
    for i in range(ni):
        if ihi[i] <= ready_s:
            continue
        g0 = max(ready_s, ilo[i] + _EPS)
        key = s * 256 + i
        slot = _hash_slot(skey, key, sshift)
        skey[slot] = key
        sg[slot] = g0
        send[slot] = ihi[i]
        spar[slot] = -1
        smove[slot] = -1
        nstates += 1
        hn, hk = heap_reserve(hn, hk, hsize, 1)
        hsize = heap_push(hn, hk, hsize, np.uint64(slot), g0 + h0, g0)

    expansions = 0
    goal_slot = -1
    while hsize > 0:
        top, _f, gu, hsize = heap_pop(hn, hk, hsize)
        slot = np.int64(top)
        if sclosed[slot] or gu > sg[slot]:
            continue
        sclosed[slot] = 1
        expansions += 1
        u = skey[slot] // 256
        end_u = send[slot]
        if u == t and end_u == np.inf:
            goal_slot = slot
            break
        if expansions >= max_exp:
            return KernelCode.BUDGET, expansions, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
        blocked = 0
        for b in range(27):
            if occ[u + block_off[b]] != 0:
                blocked |= 1 << b
        ux = u % px
        r = u // px
        uy = r % py
        uz = r // py
        # grow the visited hash (load <= 1/2) and the heap before this expansion's pushes
        if 2 * (nstates + 26 * MAX_INTERVALS) > cap:
            ncap = cap * 2
            while 2 * (nstates + 26 * MAX_INTERVALS) > ncap:
                ncap *= 2
            skey, sg, send, spar, smove, sclosed, sshift, slot = _grow_states(
                skey, sg, send, spar, smove, sclosed, cap, sshift, ncap, hn, hsize, slot)
            cap = ncap
        if hsize + 26 * MAX_INTERVALS > hn.shape[0]:
            hn, hk = heap_reserve(hn, hk, hsize, 26 * MAX_INTERVALS)
        for m in range(26):
            if blocked & _REQ[m]:
                continue
            w = u + offsets[m]
            dur = tau[m]
            latest = end_u - dur - _EPS  # leave u before its interval closes
            if latest < gu:
                continue
            nj = _safe_intervals(w, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi,
                                 jlo, jhi)
            hw = _h_s(ux + _DX[m], uy + _DY[m], uz + _DZ[m], tx, ty, tz, hc, hv)
            for j in range(nj):
                dep = max(gu, jlo[j] + _EPS)
                if dep > latest:
                    break  # intervals are sorted: later ones start later still
                arr = dep + dur
                if arr > jhi[j] - _EPS:
                    continue
                key = w * 256 + j
                z = _hash_slot(skey, key, sshift)
                if skey[z] == -1:
                    skey[z] = key
                    nstates += 1
                elif sclosed[z] or arr >= sg[z]:
                    continue
                sg[z] = arr
                send[z] = jhi[j]
                spar[z] = slot
                smove[z] = m
                hsize = heap_push(hn, hk, hsize, np.uint64(z), arr + hw, arr)
    if goal_slot < 0:
        return KernelCode.UNREACHABLE, expansions, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
    n = 0
    q = goal_slot
    while q >= 0:
        n += 1
        q = spar[q]
    pv = np.empty(n, np.int64)
    pa = np.empty(n, np.float64)
    pm = np.empty(n, np.int64)
    q = goal_slot
    for k in range(n - 1, -1, -1):
        pv[k] = skey[q] // 256
        pa[k] = sg[q]
        pm[k] = smove[q]
        q = spar[q]
    return KernelCode.OK, expansions, pv, pa, pm


# -- the pitch-limited move set ------------------------------------------------------------------


@njit
def _earliest_clear(dep, dur, n, buf_lo, buf_hi):
    """Earliest ``d >= dep`` with ``[d, d + dur]`` overlapping none of the ``n`` intervals (sorted by lo)."""
    for i in range(n):
        if buf_lo[i] >= dep + dur:
            break
        if buf_hi[i] > dep:
            dep = buf_hi[i] + _EPS
    return dep


@njit
def _sipp_lattice_kernel(occ, px, py, pad, rpx, rpy, roff, mdz, req, block_off, cptr, coff, vert, vert_anywhere,
                         sx, sy, top_z, tau, W, s, t, ready_s, max_exp,
                         keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi):
    """SIPP over a generated move set (:mod:`uavfire.motion`) from ``s`` to ``t``.

    States are keyed by the *reservation* index (one-voxel padding, that of
    :class:`~uavfire.fleet.reservations.Reservations`); occupancy is read on the
    move set's padded grid (border ``pad``). A move ``m`` from ``u`` is legal when
    none of its block bits ``req[m]`` is blocked and, if vertical, it lies in the
    take-off column (``sx, sy``, up to layer ``top_z``) or in the goal's column (or
    ``vert_anywhere``). Its departure ``d`` must keep ``[d, d + tau[m]]`` inside the
    current safe interval of ``u``, a safe interval of the target, and clear of the
    reservations of the further voxels of its cover (``coff[cptr[m]:cptr[m + 1]]``,
    reservation-index offsets): the conflict rule of
    :mod:`uavfire.fleet.reservations`. Heuristic: the relaxed-lattice time bound
    ``max_k W[k] . offset`` (seconds, consistent; :func:`uavfire.planners.lattice.gauge`).

    Returns
    -------
    code, expansions, path (reservation indices), arrival_s, move
    """
    nm = roff.shape[0]
    nw = req.shape[1]
    nb = block_off.shape[0]
    cap = 1 << 16
    skey = np.full(cap, -1, np.int64)
    sg = np.empty(cap, np.float64)
    send = np.empty(cap, np.float64)
    spar = np.empty(cap, np.int64)
    smove = np.empty(cap, np.int64)
    sclosed = np.zeros(cap, np.uint8)
    sshift = 64 - 16
    nstates = 0
    hn, hk = heap_new(4096)
    hsize = 0
    buf_lo = np.empty(1024, np.float64)
    buf_hi = np.empty(1024, np.float64)
    cov_lo = np.empty(4096, np.float64)
    cov_hi = np.empty(4096, np.float64)
    ilo = np.empty(MAX_INTERVALS, np.float64)
    ihi = np.empty(MAX_INTERVALS, np.float64)
    jlo = np.empty(MAX_INTERVALS, np.float64)
    jhi = np.empty(MAX_INTERVALS, np.float64)
    blocked = np.zeros(nw, np.uint64)
    one = np.uint64(1)

    tx = t % rpx - 1
    r = t // rpx
    ty = r % rpy - 1
    tz = r // rpy - 1
    x0 = s % rpx - 1
    r = s // rpx
    y0 = r % rpy - 1
    z0 = r // rpy - 1

    ni = _safe_intervals(s, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi, ilo, ihi)
    h0 = gauge_h(tx - x0, ty - y0, tz - z0, W, False)
    for i in range(ni):
        if ihi[i] <= ready_s:
            continue
        g0 = max(ready_s, ilo[i] + _EPS)
        key = s * 256 + i
        slot = _hash_slot(skey, key, sshift)
        skey[slot] = key
        sg[slot] = g0
        send[slot] = ihi[i]
        spar[slot] = -1
        smove[slot] = -1
        nstates += 1
        hn, hk = heap_reserve(hn, hk, hsize, 1)
        hsize = heap_push(hn, hk, hsize, np.uint64(slot), g0 + h0, g0)

    expansions = 0
    goal_slot = -1
    while hsize > 0:
        top, _f, gu, hsize = heap_pop(hn, hk, hsize)
        slot = np.int64(top)
        if sclosed[slot] or gu > sg[slot]:
            continue
        sclosed[slot] = 1
        expansions += 1
        u = skey[slot] // 256
        end_u = send[slot]
        if u == t and end_u == np.inf:
            goal_slot = slot
            break
        if expansions >= max_exp:
            return KernelCode.BUDGET, expansions, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
        ux = u % rpx - 1
        r = u // rpx
        uy = r % rpy - 1
        uz = r // rpy - 1
        uo = (ux + pad) + px * ((uy + pad) + py * (uz + pad))
        for w in range(nw):
            blocked[w] = 0
        for b in range(nb):
            if occ[uo + block_off[b]] != 0:
                blocked[b >> 6] |= one << np.uint64(b & 63)
        in_start = ux == sx and uy == sy
        in_goal = ux == tx and uy == ty
        if 2 * (nstates + nm * MAX_INTERVALS) > cap:
            ncap = cap * 2
            while 2 * (nstates + nm * MAX_INTERVALS) > ncap:
                ncap *= 2
            skey, sg, send, spar, smove, sclosed, sshift, slot = _grow_states(
                skey, sg, send, spar, smove, sclosed, cap, sshift, ncap, hn, hsize, slot)
            cap = ncap
        if hsize + nm * MAX_INTERVALS > hn.shape[0]:
            hn, hk = heap_reserve(hn, hk, hsize, nm * MAX_INTERVALS)
        for m in range(nm):
            if vert[m] and not vert_anywhere:
                if not (in_goal or (in_start and max(uz, uz + mdz[m]) <= top_z)):
                    continue
            bad = False
            for w in range(nw):
                if blocked[w] & req[m, w]:
                    bad = True
                    break
            if bad:
                continue
            dur = tau[m]
            latest = end_u - dur - _EPS
            if latest < gu:
                continue
            # reservations on the rest of the move's cover (sorted by lo)
            nc = 0
            for c in range(cptr[m], cptr[m + 1]):
                v = u + coff[c]
                h = _hash_slot(keys, v, shift)
                if keys[h] == -1:
                    continue
                node = heads[h]
                while node >= 0:
                    o = own[node]
                    if (o < ign_lo or o > ign_hi) and hi_s[node] > gu:
                        if nc == cov_lo.size:
                            nc = -1
                            break
                        a = lo_s[node]
                        b2 = hi_s[node]
                        i = nc
                        while i > 0 and cov_lo[i - 1] > a:
                            cov_lo[i] = cov_lo[i - 1]
                            cov_hi[i] = cov_hi[i - 1]
                            i -= 1
                        cov_lo[i] = a
                        cov_hi[i] = b2
                        nc += 1
                    node = nxt[node]
                if nc < 0:
                    break
            if nc < 0:
                continue  # more reservations than the buffer: treat the move as blocked (conservative)
            wv = u + roff[m]
            nj = _safe_intervals(wv, keys, heads, nxt, lo_s, hi_s, own, shift, ign_lo, ign_hi, buf_lo, buf_hi,
                                 jlo, jhi)
            wx = wv % rpx - 1
            r = wv // rpx
            wy = r % rpy - 1
            wz = r // rpy - 1
            hw = gauge_h(tx - wx, ty - wy, tz - wz, W, False)
            for j in range(nj):
                dep = max(gu, jlo[j] + _EPS)
                if nc > 0:
                    dep = _earliest_clear(dep, dur, nc, cov_lo, cov_hi)
                if dep > latest:
                    break  # intervals are sorted and dep only grows with them: later ones start later still
                arr = dep + dur
                if arr > jhi[j] - _EPS:
                    continue
                key = wv * 256 + j
                z = _hash_slot(skey, key, sshift)
                if skey[z] == -1:
                    skey[z] = key
                    nstates += 1
                elif sclosed[z] or arr >= sg[z]:
                    continue
                sg[z] = arr
                send[z] = jhi[j]
                spar[z] = slot
                smove[z] = m
                hsize = heap_push(hn, hk, hsize, np.uint64(z), arr + hw, arr)
    if goal_slot < 0:
        return KernelCode.UNREACHABLE, expansions, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
    n = 0
    q = goal_slot
    while q >= 0:
        n += 1
        q = spar[q]
    pv = np.empty(n, np.int64)
    pa = np.empty(n, np.float64)
    pm = np.empty(n, np.int64)
    q = goal_slot
    for k in range(n - 1, -1, -1):
        pv[k] = skey[q] // 256
        pa[k] = sg[q]
        pm[k] = smove[q]
        q = spar[q]
    return KernelCode.OK, expansions, pv, pa, pm


def move_durations_s(cell_m: float, uav: UAVSpec) -> np.ndarray:
    """Duration of each of the 26 moves (eq. 8-9: length over the climb / level / descent speed)."""
    return MOVE_CELLS * cell_m / uav.segment_speeds_mps(MOVES[:, 2].astype(np.float64))


class _LatticeTables:
    """The SIPP kernel's view of one (grid, move set), built once and kept on the grid's cache."""

    def __init__(self, grid: VoxelGrid, ms):
        pg = grid.padded_by(ms.pad)
        self.pg = pg
        rpx, rpy = grid.nx + 2, grid.ny + 2
        m = ms.moves
        self.roff = np.ascontiguousarray(m[:, 0] + rpx * (m[:, 1] + rpy * m[:, 2]), dtype=np.int64)
        self.mdz = np.ascontiguousarray(m[:, 2], dtype=np.int64)
        self.req = ms.required_words()
        self.block_off = ms.block_offsets(pg.px, pg.py)
        covers = [segment_cover(tuple(int(c) for c in d)) for d in m]
        self.cptr = np.concatenate([[0], np.cumsum([len(c) for c in covers])]).astype(np.int64)
        allc = np.vstack(covers) if self.cptr[-1] else np.zeros((0, 3), np.int64)
        self.coff = np.ascontiguousarray(allc[:, 0] + rpx * (allc[:, 1] + rpy * allc[:, 2]), dtype=np.int64)
        self.vert = np.ascontiguousarray(ms.vertical)


def _lattice_tables(grid: VoxelGrid, ms) -> _LatticeTables:
    cache = grid.__dict__.setdefault("_sipp_tables", {})
    key = id(ms)
    if key not in cache or cache[key][0] is not ms:
        cache[key] = (ms, _LatticeTables(grid, ms))
    return cache[key][1]


def lattice_durations_s(cell_m: float, uav: UAVSpec, ms) -> np.ndarray:
    """Duration of each move of a move set (eq. 8-9: length over the climb / level / descent speed)."""
    return ms.cells * cell_m / uav.segment_speeds_mps(ms.moves[:, 2].astype(np.float64))


def sipp_plan(grid: VoxelGrid, start, goal, uav: UAVSpec, res: Reservations, owner: int, ready_s: float,
              max_expansions: int = 50_000_000, motion=None, takeoff_top_z: int | None = None):
    """Earliest-arrival flight from ``start`` to ``goal`` against ``res``.

    ``motion`` (a :class:`~uavfire.motion.MoveSet`): a ``pitch_limited`` set is
    searched by :func:`_sipp_lattice_kernel` (its moves, sweeps and exempt vertical
    columns, ``takeoff_top_z`` the top of the take-off column); None or ``grid26``:
    the 26 unit moves.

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
    if motion is not None and motion.name != "grid26":
        return _sipp_lattice(grid, start, goal, uav, res, owner, ready_s, max_expansions, motion, takeoff_top_z, t0)
    pg = grid.padded
    tau = move_durations_s(grid.cell_m, uav)
    hc = grid.cell_m / uav.cruise_mps
    hv = grid.cell_m / max(uav.ascent_mps, uav.descent_mps)
    code, exp, pv, pa, pm = _sipp_kernel(
        pg.occ, pg.px, pg.py, pg.offsets, pg.block_offsets, tau, pg.index(start), pg.index(goal), float(ready_s),
        int(max_expansions), hc, hv, res.keys, res.heads, res.nxt, res.lo_s, res.hi_s, res.owner, res.shift,
        int(owner), int(owner),
    )
    code = KernelCode(code)
    tp = _timed(pg.unravel(pv), pa, pm, tau, ready_s) if code == KernelCode.OK else None
    return code, int(exp), tp, time.perf_counter() - t0


def _sipp_lattice(grid, start, goal, uav, res, owner, ready_s, max_expansions, ms, takeoff_top_z, t0):
    tb = _lattice_tables(grid, ms)
    pg = tb.pg
    tau = lattice_durations_s(grid.cell_m, uav, ms)
    W = cached_gauge(ms, tau, False)
    rpx, rpy = grid.nx + 2, grid.ny + 2
    rindex = lambda v: (int(v[0]) + 1) + rpx * ((int(v[1]) + 1) + rpy * (int(v[2]) + 1))  # noqa: E731
    top = grid.nz if takeoff_top_z is None else int(takeoff_top_z)
    code, exp, pv, pa, pm = _sipp_lattice_kernel(
        pg.occ, pg.px, pg.py, pg.pad, rpx, rpy, tb.roff, tb.mdz, tb.req, tb.block_off, tb.cptr, tb.coff, tb.vert,
        bool(ms.vertical_anywhere), int(start[0]), int(start[1]), top, tau, W, rindex(start), rindex(goal),
        float(ready_s), int(max_expansions), res.keys, res.heads, res.nxt, res.lo_s, res.hi_s, res.owner, res.shift,
        int(owner), int(owner),
    )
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
