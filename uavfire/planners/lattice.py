"""Best-first search over a generated move set (:mod:`uavfire.motion`): one kernel, three planners.

Exact A* (``a = 1, b = 0, w = 1``, full neighbourhood), weighted A* (``w > 1``) and
improved A* (eq. 16: distance and time terms, scheduled weights, reduced
neighbourhood) all run :func:`lattice_kernel` when the problem's motion model is
``pitch_limited``; the ``grid26`` model keeps its own unrolled kernels.

Per expansion the kernel reads the ``(2R+1) x (2R+1) x (2Rz+1)`` block around the
source once into a few 64-bit words; a move is legal when none of the block bits its
segment sweeps (:func:`uavfire.motion.supercover`) is set. Pure vertical moves are
legal only in the start's column up to ``take_top_z`` and anywhere in the goal's
column, unless the model allows hover-climbs anywhere.

Heuristics (both are exact distances in a relaxed, obstacle-free space in which
every move of the set is a feasible path, hence admissible *and* consistent):

- length: climbing ``|dz|`` over a horizontal distance ``D`` with slopes at most
  ``tan s`` (``s`` the set's steepest non-vertical move) and vertical flight
  allowed anywhere costs at least ``max(0, |dz| - D tan s) + hypot(D, min(|dz|, D tan s))``;
- time (eq. 8-9): ``dz+ / v_up + dz- / v_down + D / v_cruise``. A move of length
  ``l`` rising ``dz`` over ``h`` takes ``l / v_up`` and ``l >= dz + h v_up / v_cruise``
  whenever its slope is at most ``(1 - c^2) / 2c`` with ``c = v_up / v_cruise``
  (60 deg for the M300); the wrapper checks the set's slope against that and falls
  back to the length bound at the fastest speed otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from uavfire._numba import njit
from uavfire.planners.heap import heap_new, heap_pop, heap_push, heap_reserve

OK, UNREACHABLE, BUDGET = 0, 1, 2
#: heap entries with this bit set are deferred (rest-of-neighbourhood) expansions
DEFER = np.uint64(1) << np.uint64(63)


@njit
def h_length(ddx, ddy, ddz, tan_s):
    """Lower bound (cells) of the length still to fly over offset ``(ddx, ddy, ddz)``."""
    d = math.sqrt(float(ddx * ddx + ddy * ddy))
    climb = abs(float(ddz))
    slope = tan_s * d
    if climb <= slope:
        return math.sqrt(d * d + climb * climb)
    return (climb - slope) + math.sqrt(d * d + slope * slope)


@njit
def h_time(ddx, ddy, ddz, tan_s, v_cruise, v_up, v_down, split):
    """Lower bound (cell edges / (m/s)) of the flight time still needed (eq. 8-9)."""
    if split:
        d = math.sqrt(float(ddx * ddx + ddy * ddy))
        if ddz > 0:
            return ddz / v_up + d / v_cruise
        return -ddz / v_down + d / v_cruise
    return h_length(ddx, ddy, ddz, tan_s) / max(v_cruise, max(v_up, v_down))


@njit
def _h(ddx, ddy, ddz, tan_s, v_cruise, v_up, v_down, split, wa, wb):
    h = 0.0
    if wa > 0.0:
        h += wa * h_length(ddx, ddy, ddz, tan_s)
    if wb > 0.0:
        h += wb * h_time(ddx, ddy, ddz, tan_s, v_cruise, v_up, v_down, split)
    return h


@njit
def lattice_kernel(occ, px, py, s, t, max_exp, g, pmove, state, gen,
                   offsets, req, block_off, len_c, time_c, mdx, mdy, mdz, vert, vert_anywhere, take_top_z,
                   tan_s, v_cruise, v_up, v_down, split,
                   a0, b0, a1, b1, linear, d0_cells, h_weight, reduced, cos_cone, penalty):
    """Search from padded index ``s`` to ``t`` over a move set.

    Parameters
    ----------
    occ : uint8[:]
        Padded occupancy (nonzero = blocked), border at least the move set's pad.
    px, py : int
        Padded x and y extents.
    s, t : int
        Start and goal padded indices.
    max_exp : int
        Expansion budget.
    g : float64[:], pmove : uint8[:], state : uint32[:]
        Per-voxel buffers (``4 gen`` open, ``4 gen + 1`` expanded with the reduced
        moves only, ``4 gen + 2`` fully expanded; ``pmove`` the move that reached it).
    gen : int
        This query's generation.
    offsets : uint64[m]
        Flat offset of each move (two's complement).
    req : uint64[m, w]
        Block bits each move needs free.
    block_off : uint64[k]
        Flat offset of each block bit (two's complement).
    len_c, time_c : float64[m]
        Length (cells) and time (cells / (m/s), eq. 9) of each move.
    mdx, mdy, mdz : int64[m]
        Move components.
    vert : bool[m]
        Pure vertical moves.
    vert_anywhere : bool
        Vertical moves legal everywhere (hover-climb option).
    take_top_z : int
        Highest padded layer a vertical move may reach in the start's column.
    tan_s : float
        Tangent of the set's steepest non-vertical slope (heuristics).
    v_cruise, v_up, v_down : float
        eq. 9 speeds; ``split`` selects the time bound (module docstring).
    a0, b0, a1, b1, linear, d0_cells : float, float, float, float, bool, float
        eq. 16 weights at flight progress 0 and 1 (``linear`` interpolates by
        progress ``p = 1 - d(v, goal) / d0``).
    h_weight : float
        Heuristic weight ``w >= 1`` (1 keeps the search optimal for its cost).
    reduced : bool
        Reduced neighbourhood (heading cone, altitude hold; the rest deferred).
    cos_cone : float
        Cosine of the heading cone's half-angle.
    penalty : float
        Key increment of a deferred expansion.

    Returns
    -------
    status, expansions, deferred, cost
        ``cost`` in the cost unit of ``len_c`` / ``time_c`` (weighted sum, eq. 16).

    Notes
    -----
    eq. 6 (length), eq. 8-9 (time), eq. 13 (pitch, by the move set), eq. 16.
    """
    nm = offsets.shape[0]
    nw = req.shape[1]
    nb = block_off.shape[0]
    open_s = np.uint32(4 * gen)
    half = np.uint32(4 * gen + 1)
    full = np.uint32(4 * gen + 2)
    pxu = np.uint64(px)
    pyu = np.uint64(py)
    s = np.uint64(s)
    t = np.uint64(t)
    tx = np.int64(t % pxu)
    r = t // pxu
    ty = np.int64(r % pyu)
    tz = np.int64(r // pyu)
    sx = np.int64(s % pxu)
    r = s // pxu
    sy = np.int64(r % pyu)
    sz = np.int64(r // pyu)
    a_h = min(a0, a1) if linear else a0
    b_h = min(b0, b1) if linear else b0
    wa = h_weight * a_h
    wb = h_weight * b_h
    blocked = np.zeros(nw, np.uint64)
    kept = np.zeros(nm, np.bool_)
    hn_ = np.zeros(nm, np.float64)  # horizontal norm of each move (cone test)
    for m in range(nm):
        hn_[m] = math.sqrt(float(mdx[m] * mdx[m] + mdy[m] * mdy[m]))
    one = np.uint64(1)

    hn, hk = heap_new(1 << 16)
    g[s] = 0.0
    state[s] = open_s
    pmove[s] = 255
    size = heap_push(hn, hk, 0, s, _h(tx - sx, ty - sy, tz - sz, tan_s, v_cruise, v_up, v_down, split, wa, wb), 0.0)
    expansions = 0
    deferred = 0

    while size > 0:
        entry, fu, gu, size = heap_pop(hn, hk, size)
        is_rest = (entry & DEFER) != 0
        u = entry & ~DEFER
        su = state[u]
        if is_rest:
            if su != half:
                continue
            state[u] = full
            gu = g[u]
            deferred += 1
        else:
            if su == half or su == full:
                continue
            if u == t:
                return OK, expansions + 1, deferred, gu
        expansions += 1
        if expansions >= max_exp:
            return BUDGET, expansions, deferred, np.inf

        for w in range(nw):
            blocked[w] = 0
        any_blocked = False
        for b in range(nb):
            if occ[u + block_off[b]] != 0:
                blocked[b >> 6] |= one << np.uint64(b & 63)
                any_blocked = True
        ux = np.int64(u % pxu)
        r = u // pxu
        uy = np.int64(r % pyu)
        uz = np.int64(r // pyu)
        in_start_col = ux == sx and uy == sy
        in_goal_col = ux == tx and uy == ty

        # which moves are first-round moves (all of them unless reduced in open space)
        use_reduced = reduced and not any_blocked
        if use_reduced:
            hx = float(tx - ux)
            hy = float(ty - uy)
            hz = tz - uz
            hnorm = math.sqrt(hx * hx + hy * hy)
            has_rest = False
            for m in range(nm):
                dz = mdz[m]
                keep = True
                if dz != 0 and (hz == 0 or (dz > 0) != (hz > 0)):
                    keep = False
                elif hn_[m] > 0.0 and hnorm > 0.0:
                    if mdx[m] * hx + mdy[m] * hy < cos_cone * hn_[m] * hnorm - 1e-9:
                        keep = False
                kept[m] = keep
                if not keep:
                    has_rest = True
            if not is_rest:
                state[u] = half if has_rest else full
        elif not is_rest:
            state[u] = full

        # weights in force on the steps out of u (eq. 16 schedule)
        if linear:
            ex = float(tx - ux)
            ey = float(ty - uy)
            ez = float(tz - uz)
            p = 1.0 - math.sqrt(ex * ex + ey * ey + ez * ez) / d0_cells if d0_cells > 0.0 else 1.0
            p = min(1.0, max(0.0, p))
            au = a0 + (a1 - a0) * p
            bu = b0 + (b1 - b0) * p
        else:
            au = a0
            bu = b0

        if size + nm + 1 > hn.shape[0]:  # every move and a deferred entry: no allocation below
            hn, hk = heap_reserve(hn, hk, size, nm + 1)
        pushed = 0
        for m in range(nm):
            if use_reduced:
                if is_rest == kept[m]:  # first round: kept moves only; rest round: the others
                    continue
            if vert[m] and not vert_anywhere:
                if in_goal_col:
                    pass
                elif in_start_col and max(uz, uz + mdz[m]) <= take_top_z:
                    pass
                else:
                    continue
            bad = False
            for w in range(nw):
                if blocked[w] & req[m, w]:
                    bad = True
                    break
            if bad:
                continue
            v = u + offsets[m]
            sv = state[v]
            if sv == half or sv == full:
                continue
            ng = gu + au * len_c[m] + bu * time_c[m]
            if sv == open_s and ng >= g[v]:
                continue
            g[v] = ng
            pmove[v] = m
            state[v] = open_s
            nf = ng + _h(tx - ux - mdx[m], ty - uy - mdy[m], tz - uz - mdz[m], tan_s, v_cruise, v_up, v_down,
                         split, wa, wb)
            pushed += 1
            size = heap_push(hn, hk, size, v, nf, ng)

        if use_reduced and not is_rest and state[u] == half:
            # defer the rest of the neighbourhood; a dead end restores it at once
            nf = fu + penalty if pushed > 0 else fu
            size = heap_push(hn, hk, size, u | DEFER, nf, gu)
    return UNREACHABLE, expansions, deferred, np.inf


class LatticeTables:
    """The kernel's view of one (grid, move set): padded occupancy and per-move tables."""

    def __init__(self, grid, ms):
        self.grid = grid
        self.ms = ms
        pg = grid.padded_by(ms.pad)
        self.pg = pg
        self.offsets = ms.flat_offsets(pg.px, pg.py)
        self.offsets_u = self.offsets.view(np.uint64)
        self.req = ms.required_words()
        self.block_off_u = ms.block_offsets(pg.px, pg.py).view(np.uint64)
        self.mdx, self.mdy, self.mdz = (np.ascontiguousarray(ms.moves[:, k]) for k in range(3))
        self.vert = np.ascontiguousarray(ms.vertical)
        self.tan_s = math.tan(math.radians(ms.steepest_deg))


class LatticeBuffers:
    """Per-voxel search state for one padded grid, reused across queries (generation stamps)."""

    def __init__(self, n: int):
        # filled, not just allocated: pages are faulted in here, not inside a timed query
        self.g = np.zeros(n, np.float64)
        self.pmove = np.full(n, 255, np.uint8)
        self.state = np.zeros(n, np.uint32)
        self.gen = 0

    def next_gen(self) -> int:
        self.gen += 1
        if 4 * self.gen + 3 >= 2**32:  # stamps would wrap: start over
            self.state[:] = 0
            self.gen = 1
        return self.gen


def time_split_ok(ms, uav) -> bool:
    """Whether the split time bound (module docstring) is admissible for this set and UAV."""
    c = max(uav.ascent_mps, uav.descent_mps) / uav.cruise_mps
    if c >= 1.0:
        return False
    return math.tan(math.radians(ms.steepest_deg)) <= (1.0 - c * c) / (2.0 * c) + 1e-12


@njit
def trace_moves(t, pmove, offsets):
    """Padded indices from the start to ``t`` by following the stored moves (255 = start)."""
    n = 1
    v = t
    while pmove[v] != 255:
        v -= offsets[pmove[v]]
        n += 1
    out = np.empty(n, np.int64)
    v = t
    for k in range(n - 1, -1, -1):
        out[k] = v
        if k:
            v -= offsets[pmove[v]]
    return out


def lattice_search(tables: LatticeTables, buf: LatticeBuffers, start, goal, uav, *, a0=1.0, b0=0.0,
                   a1=None, b1=None, h_weight=1.0, reduced=False, cone_deg=180.0, penalty_cells=0.0,
                   max_expansions=200_000_000, takeoff_top_z=None):
    """Run :func:`lattice_kernel`; returns ``(code, expansions, deferred, cost, path_voxels)``.

    ``cost`` is ``sum a(p) len_m + b(p) time_s`` of the path (metres and seconds, eq. 16);
    ``path_voxels`` is an ``(n, 3)`` array (None unless ``code == OK``). ``takeoff_top_z``
    is the highest layer a vertical climb in the start's column may reach (None: the
    whole column).
    """
    ms = tables.ms
    pg = tables.pg
    cell = tables.grid.cell_m
    linear = a1 is not None or b1 is not None
    a1 = a0 if a1 is None else a1
    b1 = b0 if b1 is None else b1
    # Costs per cell edge (metres / cell_m, seconds / cell_m): with a = 1, b = 0 the sums
    # are the plain move lengths, so equal costs tie exactly and the tie-break holds.
    vz = np.where(ms.moves[:, 2] > 0, uav.ascent_mps, np.where(ms.moves[:, 2] < 0, uav.descent_mps, uav.cruise_mps))
    len_c = ms.cells.copy()
    time_c = ms.cells / vz
    d0 = float(np.linalg.norm(np.subtract(goal, start)))
    a_h, b_h = min(a0, a1), min(b0, b1)
    penalty = penalty_cells * h_weight * (a_h + b_h / uav.cruise_mps)
    top = (pg.pz - 1) if takeoff_top_z is None else int(takeoff_top_z) + pg.pad
    gen = buf.next_gen()
    code, exp, deferred, cost = lattice_kernel(
        pg.occ, pg.px, pg.py, pg.index(start), pg.index(goal), int(max_expansions), buf.g, buf.pmove, buf.state, gen,
        tables.offsets_u, tables.req, tables.block_off_u, len_c, time_c, tables.mdx, tables.mdy, tables.mdz,
        tables.vert, bool(ms.vertical_anywhere), top, tables.tan_s, float(uav.cruise_mps), float(uav.ascent_mps),
        float(uav.descent_mps), time_split_ok(ms, uav), float(a0), float(b0), float(a1), float(b1), bool(linear), d0,
        float(h_weight), bool(reduced), math.cos(math.radians(cone_deg)), float(penalty),
    )
    path = pg.unravel(trace_moves(pg.index(goal), buf.pmove, tables.offsets)) if code == OK else None
    return code, exp, deferred, cost * cell, path
