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
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, SQRT2, SQRT3, VoxelGrid
from uavfire.planners.heap import heap_new, heap_pop, heap_push, heap_reserve
from uavfire.uav import UAVSpec
from uavfire.fleet.reservations import Reservations, _hash_slot

_OK, _UNREACHABLE, _BUDGET = 0, 1, 2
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
    ax = abs(x - tx)
    ay = abs(y - ty)
    az = abs(z - tz)
    vz = az * hv
    if ax < ay:
        ax, ay = ay, ax
    if ay < az:
        ay, az = az, ay
    if ax < ay:
        ax, ay = ay, ax
    oc = (ax + (SQRT2 - 1.0) * ay + (SQRT3 - SQRT2) * az) * hc
    return max(oc, vz)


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
            return _BUDGET, expansions, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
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
                    z = remap[q]
                    p2[z] = remap[spar[q]] if spar[q] >= 0 else -1
            for q in range(hsize):
                hn[q] = np.uint64(remap[np.int64(hn[q])])
            slot = remap[slot]
            skey, sg, send, spar, smove, sclosed = k2, g2, e2, p2, m2, c2
            cap = ncap
            sshift = nshift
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
        return _UNREACHABLE, expansions, np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)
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
    return _OK, expansions, pv, pa, pm


def move_durations_s(cell_m: float, uav: UAVSpec) -> np.ndarray:
    """Duration of each of the 26 moves (eq. 8-9: length over the climb / level / descent speed)."""
    return MOVE_CELLS * cell_m / uav.segment_speeds_mps(MOVES[:, 2].astype(np.float64))


def sipp_plan(grid: VoxelGrid, start, goal, uav: UAVSpec, res: Reservations, owner: int, ready_s: float,
              max_expansions: int = 50_000_000):
    """Earliest-arrival flight from ``start`` to ``goal`` against ``res``.

    Returns
    -------
    code : int
        0 ok, 1 unreachable, 2 expansion budget exhausted.
    expansions : int
    tp : TimedPath or None
        Waypoints with waits: ``wait_s[0]`` is the ground hold.
    runtime_s : float
    """
    from uavfire.fleet.deconflict import TimedPath

    t0 = time.perf_counter()
    pg = grid.padded
    tau = move_durations_s(grid.cell_m, uav)
    hc = grid.cell_m / uav.cruise_mps
    hv = grid.cell_m / max(uav.ascent_mps, uav.descent_mps)
    code, exp, pv, pa, pm = _sipp_kernel(
        pg.occ, pg.px, pg.py, pg.offsets, pg.block_offsets, tau, pg.index(start), pg.index(goal), float(ready_s),
        int(max_expansions), hc, hv, res.keys, res.heads, res.nxt, res.lo_s, res.hi_s, res.owner, res.shift,
        int(owner), int(owner),
    )
    tp = None
    if code == _OK:
        vox = pg.unravel(pv)
        n = len(vox)
        wait = np.zeros(n)
        # departure from waypoint k = arrival at k+1 minus the move's duration
        dep = pa[1:] - tau[pm[1:]] if n > 1 else np.zeros(0)
        wait[0] = max(0.0, (dep[0] if n > 1 else pa[0]) - ready_s)
        if n > 2:
            wait[1:-1] = np.maximum(dep[1:] - pa[1:-1], 0.0)
        wait[wait < 1e-9] = 0.0  # float noise of arrival - duration, not a wait
        tp = TimedPath(vox, wait, float(ready_s))
    return code, int(exp), tp, time.perf_counter() - t0
