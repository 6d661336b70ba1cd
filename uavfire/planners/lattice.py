"""Best-first search over a generated move set (:mod:`uavfire.motion`): one kernel, three planners.

Exact A* (``a = 1, b = 0, w = 1``, full neighbourhood), weighted A* (``w > 1``) and
improved A* (eq. 16: distance and time terms, scheduled weights, reduced
neighbourhood) all run :func:`lattice_kernel` when the problem's motion model is
``pitch_limited``; the ``grid26`` model keeps its own unrolled kernels.

Per expansion the kernel reads the ``(2R+1) x (2R+1) x (2Rz+1)`` block around the
source once into a few 64-bit words (from a padded occupancy bitset, :func:`read_block`); a move is legal when none of the block bits its
segment sweeps (:func:`uavfire.motion.supercover`) is set. Pure vertical moves are
legal only in the start's column up to ``take_top_z`` and anywhere in the goal's
column, unless the model allows hover-climbs anywhere.

Heuristic: the exact obstacle-free cost of the *relaxed* lattice, in which a move may
be flown any non-negative real number of times. Its value at an offset ``D`` is
``max_k w_k . D`` over the vertices ``w_k`` of ``{w : w . d_m <= c_m for every move m}``
(``c_m`` the move's cost, with the weights' smallest values), which :func:`gauge` finds
as the facets of the convex hull of the points ``d_m / c_m``. Every move satisfies
``w . d_m <= c_m``, so the bound is admissible and consistent (``h(u) <= c(u, v) + h(v)``);
with length costs it is the 3D analogue of the octile distance for this move set. The
move set and costs are symmetric in x, y and their swap, so the kernel folds the
offset to ``|dx| >= |dy| >= 0`` and keeps only the vertices with ``w_x >= w_y >= 0``.
Pure vertical moves are in the relaxation (they are legal in the exempt columns), so
the bound holds in every vertical mode.
"""

from __future__ import annotations

import functools
import math
import mmap
import weakref

import numpy as np

from uavfire._numba import borrowed, max_dot3_8, njit, prefetch
from uavfire.planners import gauge_store
from uavfire.planners.common import KernelCode
from uavfire.planners.heap import (POS_BITS, POS_MASK, split_heap_cap, split_heap_clear, split_heap_decrease,
                                  split_heap_grow, split_heap_new, split_heap_pop, split_heap_push, split_heap_update)
from uavfire.resources import rss_mb

# ---------------------------------------------------------------------------
# Where a kernel keeps a voxel's search state: bricks of 8 x 8 x 4 voxels (x, y, z).
#
# Node ``u`` (a heap entry, an index into every per-voxel array) is
# ``brick << 8 | lz << 6 | ly << 3 | lx``, bricks ordered x, then y, then z over the
# padded grid. A search touches a few per cent of a city's voxels (2.2-2.6 M of 107 M
# in a 42-mission large-city job), in blobs around its paths: in row-major order they
# are spread over 4 KB pages holding 512 voxels of one x-row each (and 2 MB pages on
# transparent huge pages), so a job kept 290 MB of exact A* state words resident for
# 18 MB of data; in bricks a page holds 2-4 bricks of neighbouring voxels. A move's
# target is ``u + brick_delta[u & 255, m]`` (one load from a 100 KB table, as the
# row-major offset was one load), and a voxel's padded coordinates come from its node by
# two divisions per expansion.
BRICK_BITS_X, BRICK_BITS_Y, BRICK_BITS_Z = 3, 3, 2
BRICK_VOXELS = 1 << (BRICK_BITS_X + BRICK_BITS_Y + BRICK_BITS_Z)


@njit
def brick_node(x, y, z, nbx, nby):
    """Node of padded voxel ``(x, y, z)`` on a brick grid ``nbx`` x ``nby`` bricks per layer."""
    b = ((z >> 2) * nby + (y >> 3)) * nbx + (x >> 3)
    return np.uint64((b << 8) | ((z & 3) << 6) | ((y & 7) << 3) | (x & 7))


@njit
def brick_xyz(u, nbx, nby):
    """Padded coordinates ``(x, y, z)`` (int64) of node ``u``."""
    loc = np.int64(u & np.uint64(255))
    b = np.int64(u >> np.uint64(8))
    bx = b % nbx
    r = b // nbx
    return bx * 8 + (loc & 7), (r % nby) * 8 + ((loc >> 3) & 7), (r // nby) * 4 + (loc >> 6)


def brick_deltas(moves: np.ndarray, nbx: int, nby: int) -> np.ndarray:
    """``uint64[256, m]``: node of ``u + move`` minus node ``u`` (two's complement), per local
    position of ``u`` in its brick.

    In numba, not numpy: an altitude-shift ramp builds tables for its own small box each
    time (15,000 per dual-city RRT* run), and the numpy version's dozen temporaries of
    256 x m took 0.3 ms each, 1.4 % of the run."""
    mv = np.ascontiguousarray(moves, dtype=np.int64)
    out = np.empty((BRICK_VOXELS, mv.shape[0]), np.int64)
    _brick_deltas_kernel(mv[:, 0].copy(), mv[:, 1].copy(), mv[:, 2].copy(), int(nbx), int(nby), out)
    return out.view(np.uint64)


@njit
def _brick_deltas_kernel(mx, my, mz, nbx, nby, out):
    """:func:`brick_deltas` into ``out`` (int64[256, m])."""
    for loc in range(out.shape[0]):
        lx, ly, lz = loc & 7, (loc >> 3) & 7, loc >> 6
        for m in range(mx.shape[0]):
            x, y, z = lx + mx[m], ly + my[m], lz + mz[m]
            # arithmetic shifts (signed): floor division, so a move into the brick before is -1 brick
            brick = ((z >> 2) * nby + (y >> 3)) * nbx + (x >> 3)
            out[loc, m] = (brick << 8) + ((z & 3) << 6) + ((y & 7) << 3) + (x & 7) - loc


def lazy_zeros(n: int, dtype) -> np.ndarray:
    """A zero array of ``n`` entries whose pages are mapped on first touch, 4 KB at a time.

    An anonymous mapping with transparent huge pages off (``MADV_NOHUGEPAGE``): numpy
    asks for huge pages on large arrays, and a 2 MB page brought in by one touched
    voxel would make a job's resident size the sum of 2 MB regions its searches
    reached instead of the bricks they touched.
    """
    dtype = np.dtype(dtype)
    nbytes = int(n) * dtype.itemsize
    if nbytes < 1 << 20:
        return np.zeros(n, dtype)
    mm = mmap.mmap(-1, nbytes, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    if hasattr(mmap, "MADV_NOHUGEPAGE"):
        mm.madvise(mmap.MADV_NOHUGEPAGE)
    return np.frombuffer(mm, dtype=dtype, count=n)


#: bitsets up to this many words (a 4 MB padded bool copy) are packed in one call
SMALL_BITS_WORDS = 1 << 16
#: :func:`occupancy_bits` per (grid, pad): identity-keyed on the grid, shared by the planners of a job
_BITS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def occupancy_bits(grid, pad: int) -> tuple[np.ndarray, int]:
    """The padded occupancy as a bitset: ``(bits, row_words)``.

    Bit ``x & 63`` of word ``(z * py + y) * row_words + (x >> 6)`` is set when padded
    voxel ``(x, y, z)`` is blocked (nonzero, or in the ``pad``-wide border). One bit a
    voxel: 13 MB for the ``large`` city instead of a 107 MB padded uint8 copy, which
    also stays in the last-level cache. Each row has a spare word, so a block read of
    ``x - R .. x + R`` may always load the word after the one holding ``x - R``.
    """
    per = _BITS.setdefault(grid, {})
    if pad not in per:
        nz, ny, nx = grid.shape
        px, py, pz = nx + 2 * pad, ny + 2 * pad, nz + 2 * pad
        rw = (px + 63) // 64 + 1
        if pz * py * rw <= SMALL_BITS_WORDS:  # a small box (deconfliction's ramps): one shot, no layer loop
            padded = np.ones((pz, py, rw * 64), np.bool_)
            padded[pad:pad + nz, pad:pad + ny, pad:pad + nx] = grid.occ != 0
            bits = np.packbits(padded, axis=2, bitorder="little").view(np.uint64)
        else:
            bits = np.empty((pz, py, rw), np.uint64)
            layer = np.ones((py, rw * 64), np.bool_)
            for z in range(pz):  # a layer at a time: no padded uint8 copy of the whole grid
                layer[:] = True
                if pad <= z < pad + nz:
                    layer[pad:pad + ny, pad:pad + nx] = grid.occ[z - pad] != 0
                bits[z] = np.packbits(layer, axis=1, bitorder="little").view(np.uint64)
        per[pad] = (bits.reshape(-1), rw)
    return per[pad]


@njit
def read_block(bits, rw, ux, uy, uz, py, reach, row_dy, row_dz, blocked):
    """Fill ``blocked`` with the block bits (:meth:`uavfire.motion.MoveSet.block_bit`) around
    padded voxel ``(ux, uy, uz)``; returns whether any is set.

    A block row (fixed ``dy``, ``dz``) is ``2 reach + 1`` consecutive bits of one bitset
    row: two loads and a funnel shift, instead of a byte read per block voxel.
    """
    for w in range(blocked.shape[0]):
        blocked[w] = 0
    bw = 2 * reach + 1
    mask = (np.uint64(1) << np.uint64(bw)) - np.uint64(1)
    lo = ux - reach
    w0 = lo >> 6
    sh = np.uint64(lo & 63)
    sh2 = np.uint64(63) - sh
    one = np.uint64(1)
    anyb = np.uint64(0)
    for ri in range(row_dy.shape[0]):
        base = np.uint64(((uz + row_dz[ri]) * py + uy + row_dy[ri]) * rw + w0)
        win = ((bits[base] >> sh) | ((bits[base + one] << sh2) << one)) & mask
        if win:
            anyb |= win
            p = ri * bw
            q = np.uint64(p & 63)
            blocked[p >> 6] |= win << q
            if (p & 63) + bw > 64:
                blocked[(p >> 6) + 1] |= win >> (np.uint64(64) - q)
    return anyb != 0


@njit
def voxel_clear(bits, rw, px, py, pz, nbx, nby, nbz, reach, reach_z):
    """``uint64[bricks * 4]``: bit ``u & 63`` of word ``u >> 6`` set where node ``u``'s own block
    (:func:`read_block`: ``+-reach`` in x and y, ``+-reach_z`` in z) lies inside the padded
    grid and none of its bits is set, so that an expansion at ``u`` needs no block read and
    no sweep test (it would find no bit set). On the large city 85 % of the exact search's
    expansions are clear by this test, 58 % by the test it replaced (every voxel of the
    node's 8 x 8 x 4 brick clear).

    Per padded row ``(z, y)``: the OR of the block's rows around it, grown by ``reach`` in x
    by shifts; the clear bits of 8 consecutive x are one byte of a brick's words (node
    ``brick << 8 | lz << 6 | ly << 3 | lx``).
    """
    out = np.zeros(nbx * nby * nbz * 4, np.uint64)
    ob = out.view(np.uint8)
    d = np.zeros(rw + 2, np.uint64)  # the row's OR, a zero word either side for the x shifts
    e = np.zeros(rw, np.uint64)
    one = np.uint64(1)
    for z in range(reach_z, pz - reach_z):
        for y in range(reach, py - reach):
            d[:] = 0
            for dz in range(-reach_z, reach_z + 1):
                for dy in range(-reach, reach + 1):
                    base = ((z + dz) * py + y + dy) * rw
                    for w in range(rw):
                        d[w + 1] |= bits[base + w]
            for w in range(rw):
                acc = d[w + 1]
                for k in range(1, reach + 1):
                    sk = np.uint64(k)
                    # bit x of the result: any bit x - k .. x + k of the row (words w - 1, w, w + 1)
                    acc |= (d[w + 1] << sk) | (d[w] >> (np.uint64(64) - sk))
                    acc |= (d[w + 1] >> sk) | (d[w + 2] << (np.uint64(64) - sk))
                e[w] = ~acc
            # x < reach or x >= px - reach: the block leaves the grid (those voxels are the border anyway)
            row_b = ((z >> 2) * nby + (y >> 3)) * nbx
            sub = ((z & 3) << 3) | (y & 7)  # byte of the brick's 32 bytes: 8 lz + ly
            for bx in range(nbx):
                x0 = 8 * bx
                byte = (e[x0 >> 6] >> np.uint64(x0 & 63)) & np.uint64(255)
                for lx in range(8):
                    x = x0 + lx
                    if x < reach or x >= px - reach:
                        byte &= ~(one << np.uint64(lx))
                ob[(row_b + bx) * 32 + sub] = np.uint8(byte)
    return out


@njit(inline="always")  # measured: called, not inlined, it cost its arguments' pushes at every push
def gauge_h(ddx, ddy, ddz, W, fold_z):
    """The relaxed-lattice lower bound of the cost still to pay over offset ``(ddx, ddy, ddz)``.

    ``fold_z``: the costs are the same up and down (length only), so ``W`` holds only
    the vertices with ``w_z >= 0`` and the offset is folded to ``|dz|``.
    """
    ax = abs(ddx)
    ay = abs(ddy)
    if ay > ax:
        ax, ay = ay, ax
    az = abs(ddz) if fold_z else ddz
    h = 0.0
    for k in range(W.shape[0]):
        v = W[k, 0] * ax + W[k, 1] * ay + W[k, 2] * az
        if v > h:
            h = v
    return h


@njit(inline="always")
def gauge_h8(ddx, ddy, ddz, wx, wy, wz):
    """:func:`gauge_h` with ``fold_z``, the vertices as three rows of a multiple of 8 (zero-padded,
    :func:`gauge_lanes`), 8 at a time (:func:`~uavfire._numba.max_dot3_8`): the same value, each
    vertex's sum rounded as in :func:`gauge_h` (a zero vertex adds 0, the bound's own floor)."""
    ax = abs(ddx)
    ay = abs(ddy)
    if ay > ax:
        ax, ay = ay, ax
    fx = np.float64(ax)
    fy = np.float64(ay)
    fz = np.float64(abs(ddz))
    h = 0.0
    for k in range(0, wx.shape[0], 8):
        h = max(h, max_dot3_8(wx, wy, wz, k, fx, fy, fz))
    return h


def gauge_lanes(W: np.ndarray) -> np.ndarray:
    """``W`` (k, 3) as float64[3, 8 ceil(k / 8)]: its columns as rows, zero-padded (:func:`gauge_h8`)."""
    k8 = max(8, -(-W.shape[0] // 8) * 8)
    out = np.zeros((3, k8))
    out[:, : W.shape[0]] = W.T
    return out


@njit
def _h_now(ddx, ddy, ddz, Wl, Wt, W0, W1, fold_z, p, a, b, hw, coupled, t_so_far, last_c):
    """eq. 16's ``w (a C1n + b C2n)`` with the weights ``a = a(p)``, ``b = b(p)`` in force now.

    Coupled (eq. 10): ``a`` times the relaxed-lattice length still to fly plus ``b`` times
    its time past the fleet's last arrival ``last_c``. Otherwise the relaxed-lattice cost
    of the steps at weights ``(a(p), b(p))``, bounded below by ``(1 - p) B_0 + p B_1``
    (the bound is concave in the weights, which are linear in ``p``; ``B_q`` from the
    gauges ``W0``, ``W1`` of the step costs at progress 0 and 1): for a constant schedule
    exactly the bound the smallest-weights search uses. Kernel units throughout.
    """
    if coupled:
        h = 0.0
        if a > 0.0:
            h += a * gauge_h(ddx, ddy, ddz, Wl, True)
        if b > 0.0:
            h += b * max(0.0, t_so_far + gauge_h(ddx, ddy, ddz, Wt, False) - last_c)
        return hw * h
    h = gauge_h(ddx, ddy, ddz, W0, fold_z)
    if p > 0.0:
        h = (1.0 - p) * h + p * gauge_h(ddx, ddy, ddz, W1, fold_z)
    return hw * h


@njit(inline="always")
def gauge_h8z(ddx, ddy, ddz, wx, wy, wz, fold_z):
    """:func:`gauge_h` 8 vertices at a time (:func:`gauge_h8`), folded in z or not (``ddz`` signed):
    the same value to the bit (each vertex's sum rounded as in :func:`gauge_h`, the max exact)."""
    ax = abs(ddx)
    ay = abs(ddy)
    if ay > ax:
        ax, ay = ay, ax
    fx = np.float64(ax)
    fy = np.float64(ay)
    fz = np.float64(abs(ddz) if fold_z else ddz)
    h = 0.0
    for k in range(0, wx.shape[0], 8):
        h = max(h, max_dot3_8(wx, wy, wz, k, fx, fy, fz))
    return h


@njit(inline="always")
def _h_now8(ddx, ddy, ddz, lx, ly, lz, tx_, ty_, tz_, x0, y0, z0, x1, y1, z1, fold_z, p, a, b, hw, coupled,
            t_so_far, last_c):
    """:func:`_h_now` with its gauges ``Wl, Wt, W0, W1`` as lanes (:func:`gauge_lanes`: ``lx, ly, lz``
    ..., :func:`gauge_h8z`): the same value to the bit, the same operations in the same order."""
    if coupled:
        h = 0.0
        if a > 0.0:
            h += a * gauge_h8z(ddx, ddy, ddz, lx, ly, lz, True)
        if b > 0.0:
            h += b * max(0.0, t_so_far + gauge_h8z(ddx, ddy, ddz, tx_, ty_, tz_, False) - last_c)
        return hw * h
    h = gauge_h8z(ddx, ddy, ddz, x0, y0, z0, fold_z)
    if p > 0.0:
        h = (1.0 - p) * h + p * gauge_h8z(ddx, ddy, ddz, x1, y1, z1, fold_z)
    return hw * h


@njit(inline="always")
def candidate_moves(row, any_blocked, in_start_col, in_goal_col, vert_anywhere, uz, take_top_z, succ, nsucc, lvl,
                    nlvl, vert, mdz, blocked, req, nw, cand):
    """The moves an expansion tries, in move order, and how many: ``(moves, n)``.

    In open air outside the exempt columns (most expansions) they are the level successor
    list ``lvl[row]`` as it is; elsewhere the successors ``succ[row]`` that pass the vertical
    rule (take-off column up to ``take_top_z``, the goal's column, or ``vert_anywhere``) and,
    when the block was read (``any_blocked``), whose swept block bits ``req[m]`` are all free,
    written into the scratch ``cand``. Shared by :func:`lattice_exact_kernel` and
    :func:`lattice_kernel`; inlined, as the loop it was.
    """
    if any_blocked or ((in_start_col or in_goal_col) and not vert_anywhere):
        sr = succ[row]
        nc = 0
        # ``blocked`` holds this expansion's block only if it was read: a clear node in an
        # exempt column tests no sweep (its scratch words are an earlier expansion's)
        nwt = nw if any_blocked else 0
        for k in range(nsucc[row]):
            m = sr[k]  # uint64: unsigned indices below, no wraparound select on each table read
            ok = (not vert[m] or vert_anywhere or in_goal_col
                  or (in_start_col and max(uz, uz + mdz[m]) <= take_top_z))
            hit = np.uint64(0)
            for w in range(nwt):
                hit |= blocked[w] & req[m, w]
            cand[nc] = m
            nc += np.int64(ok & (hit == np.uint64(0)))
        return cand, nc
    return lvl[row], nlvl[row]


@njit
def lattice_kernel(bits, rw, py, nbx, nby, s, t, max_exp, word, pos, g, gen, hf, hgv, size, expansions, deferred,
                   delta, req, reach, row_dy, row_dz, len_c, time_c, mdx, mdy, mdz, vert, vert_anywhere, take_top_z,
                   W8, fold_z, a0, b0, a1, b1, linear, c0, reduced, cos_cone, penalty,
                   coupled, last_c, Wt8, wb, gt, gs, succ, nsucc, lvl, nlvl, h_now, Wl8, W08, W18, hw, vclear,
                   blocked, cand, rel, relg, chn):
    """Search from padded index ``s`` to ``t`` over a move set, resumable.

    Parameters
    ----------
    bits : uint64[:], rw : int
        Padded occupancy bitset and its words per row (:func:`occupancy_bits`).
    py : int
        Padded y extent.
    nbx, nby : int
        Bricks per row and per layer (:func:`brick_node`).
    s, t : int
        Start and goal nodes.
    max_exp : int
        Expansion budget.
    word : uint64[:], pos : uint32[:]
        Per-voxel state words in the exact kernel's layout (:data:`TAG_SHIFT`: tag, move,
        heap position), with the tag ``4 gen`` open, ``4 gen + 1`` expanded with the
        reduced moves only (its deferred rest is the voxel's heap entry), ``4 gen + 2``
        fully expanded; any other tag is unseen. ``pos`` is ``word`` as uint32 (the heap
        writes positions into the words' low halves).
    g : float64[:]
        Per-voxel ``g`` (valid where the word's tag is this generation's), at ``g[v gs]``.
    gen : int
        This query's generation (below :data:`GWORD_GENS`).
    hf, hgv : float64[:]
        The indexed heap (decrease-key, :func:`~uavfire.planners.heap.split_heap_new`): each
        voxel is in it at most once, its open entry or its deferred rest, so the heap is
        the open set (lazy deletion kept about 1.8 stale copies per expansion and a heap
        several times the open set on the large city). Never grown here: when fewer than
        one expansion's worth of entries is left the kernel returns ``RUNNING``; the caller
        grows it and calls again.
    size, expansions, deferred : int
        0, 0, 0 to start; the returned values to resume after ``RUNNING``.
    delta : uint64[256, m]
        Node offset of each move per local position in a brick (:func:`brick_deltas`).
    req : uint64[m, w]
        Block bits each move needs free.
    reach : int, row_dy, row_dz : int64[k]
        The block's half-width and the ``(dy, dz)`` of each of its rows (:func:`read_block`).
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
    W8 : float64[3, 8 j]
        Folded vertices of the heuristic (:func:`gauge`), the heuristic weight included, as
        lanes (:func:`gauge_lanes`, evaluated by :func:`gauge_h8z`: the values of
        :func:`gauge_h` to the bit).
    fold_z : bool
        The costs are symmetric in z: fold ``dz`` too (:func:`gauge_h`).
    a0, b0, a1, b1, linear, c0 : float, float, float, float, bool, float
        eq. 16 weights at flight progress 0 and 1; ``linear`` interpolates by the
        progress ``p = g(v) / c0``, the cost paid so far over the least total cost
        ``c0`` (the heuristic at the start, unweighted). A progress measured by the
        distance still to go would let a search climb in spirals at the base, where
        time is nearly free, and measured by cost it cannot: spiralling pays.
        
    reduced : bool
        Reduced neighbourhood (heading cone, altitude hold; the rest deferred).
    cos_cone : float
        Cosine of the heading cone's half-angle.
    penalty : float
        Key increment of a deferred expansion.
    coupled : bool
        Measure the time term against the fleet's last arrival (eq. 10, the "last
        drone" of eq. 16): a step costs ``b`` times only the part of its time that
        lies past ``last_c``, so the sum is how much this flight delays the fleet.
    last_c : float
        The fleet's last arrival so far, relative to this flight's start (kernel units).
    Wt8 : float64[3, 8 j]
        Unweighted time gauge (for the coupled bound), as lanes; ``wb`` its weight ``w min b``.
    gt : float64[:], gs : int
        Per-voxel flight time so far (used only when ``coupled``; size 1 otherwise), and the
        stride of both per-voxel float arrays: node ``v``'s ``g`` is ``g[v gs]``, its time
        ``gt[v gs]``. Coupled, ``g`` and ``gt`` are one array's even and odd entries
        (``gs = 2``: a target's ``g`` and time on one cache line); otherwise ``gs = 1``.
    succ : uint64[m + 1, m], nsucc : int64[m + 1]
        The moves that may follow move ``k`` (:meth:`LatticeTables.successors`, in move
        order; row ``m`` the start's): the horizontal turn between them is within the yaw
        limit (eq. 14). A voxel keeps one label (the move that reached it first at its best
        cost), so with a yaw limit the search is restricted, not exact in (voxel, heading)
        space; without a limit every row holds every move.
    lvl : uint64[m + 1, m], nlvl : int64[m + 1]
        ``succ`` without the vertical moves (:meth:`LatticeTables.level_successors`): the
        candidates of an expansion in open air outside the exempt columns.
    h_now : bool
        eq. 16 as written: the bounds still to go, ``C1n`` (length gauge ``Wl``) and
        ``C2n`` (time gauge ``Wt``, past ``last_c`` when ``coupled``), weighted by the
        ``a`` and ``b`` in force at the voxel's own progress, times ``hw``. Not a lower
        bound of the scheduled cost still to pay (the later ``a`` is smaller), so the
        search is greedier than with ``W``, which uses the schedule's smallest weights.
    Wl8, W08, W18 : float64[3, 8 j]
        Unweighted gauges of the length (folded in z) and of the step costs at progress
        0 and 1 (folded as ``W``), as lanes, for ``h_now`` (:func:`_h_now`).
    hw : float
        Heuristic weight (``h_now`` only; ``W`` has it built in).
    vclear : uint64[:]
        Voxels whose whole block is free (:func:`voxel_clear`): an expansion there reads
        no block and tests no sweep, as in :func:`lattice_exact_kernel`.
    blocked : uint64[w], cand, rel : uint64[m], relg, chn : float64[m]
        Scratch: the block bits of an expansion, its candidate and relaxed moves, the
        relaxed moves' ``g``, and each move's horizontal norm times ``cos_cone``.

    Returns
    -------
    status, expansions, deferred, cost, size
        ``cost`` in the cost unit of ``len_c`` / ``time_c`` (weighted sum, eq. 16);
        ``size`` the heap entries in use (to resume after ``RUNNING``). Entries are ordered
        by ``f``, ties by the larger ``g``; which of several equal-key entries comes out
        first depends on the heap's layout. An improved open voxel's entry moves to its
        new key, up or down (:func:`~uavfire.planners.heap.split_heap_update`: with
        ``h_now`` the key need not fall with ``g``).

    Notes
    -----
    eq. 6 (length), eq. 8-9 (time), eq. 13 (pitch, by the move set), eq. 16.

    The expansion is :func:`lattice_exact_kernel`'s: successor lists instead of a turn test
    per move, the level list in open air outside the exempt columns, the next node's
    targets asked for before the pop, and two passes, one deciding without branches on
    loaded values which moves relax, one pushing those in move order. Each relaxation
    touches only its own target, so the pushes, their keys and their order are those of
    one pass over every move (the rows are the same to the bit).
    """
    bits, word, pos, g, hf, hgv = borrowed(bits), borrowed(word), borrowed(pos), borrowed(g), borrowed(hf), borrowed(hgv)
    delta, req, row_dy, row_dz, len_c = borrowed(delta), borrowed(req), borrowed(row_dy), borrowed(row_dz), borrowed(len_c)
    time_c, mdx, mdy, mdz, vert = borrowed(time_c), borrowed(mdx), borrowed(mdy), borrowed(mdz), borrowed(vert)
    gt, succ, nsucc, lvl, nlvl = borrowed(gt), borrowed(succ), borrowed(nsucc), borrowed(lvl), borrowed(nlvl)
    vclear = borrowed(vclear)
    W8, Wt8, Wl8, W08, W18 = borrowed(W8), borrowed(Wt8), borrowed(Wl8), borrowed(W08), borrowed(W18)
    wx, wy, wz = W8[0], W8[1], W8[2]
    tlx, tly, tlz = Wt8[0], Wt8[1], Wt8[2]
    llx, lly, llz = Wl8[0], Wl8[1], Wl8[2]
    x0_, y0_, z0_ = W08[0], W08[1], W08[2]
    x1_, y1_, z1_ = W18[0], W18[1], W18[2]
    nm = delta.shape[1]
    nw = req.shape[1]
    open_t = np.uint64(4 * gen)
    half_t = open_t + np.uint64(1)
    full_t = open_t + np.uint64(2)
    open_w = open_t << _TAG_SHIFT
    half_w = half_t << _TAG_SHIFT
    full_w = full_t << _TAG_SHIFT
    s = np.uint64(s)
    gs = np.uint64(gs)
    t = np.uint64(t)
    tx, ty, tz = brick_xyz(t, nbx, nby)
    sx, sy, sz = brick_xyz(s, nbx, nby)
    blocked, cand, rel, relg, chn = borrowed(blocked), borrowed(cand), borrowed(rel), borrowed(relg), borrowed(chn)
    # a move out of the cone or against the goal's altitude exists whatever the heading
    # when the set has up and down moves (altitude hold drops every vertical part at hz = 0)
    has_up = False
    has_down = False
    for m in range(nm):
        chn[m] = cos_cone * math.sqrt(float(mdx[m] * mdx[m] + mdy[m] * mdy[m]))
        has_up |= mdz[m] > 0
        has_down |= mdz[m] < 0

    room = hgv.shape[0] // 2 - nm - 1  # an expansion pushes at most every move and its rest
    first = size == 0 and expansions == 0 and deferred == 0
    if first:
        word[s] = open_w | (np.uint64(255) << _MOVE_SHIFT)
        g[s * gs] = 0.0
        if coupled:
            gt[s * gs] = 0.0
    if h_now:
        h0 = _h_now8(tx - sx, ty - sy, tz - sz, llx, lly, llz, tlx, tly, tlz, x0_, y0_, z0_, x1_, y1_, z1_, fold_z,
                     0.0, a0, b0, hw, coupled, 0.0, last_c)
    else:
        h0 = gauge_h8z(tx - sx, ty - sy, tz - sz, wx, wy, wz, fold_z)
        if coupled:
            h0 += wb * max(0.0, gauge_h8z(tx - sx, ty - sy, tz - sz, tlx, tly, tlz, False) - last_c)
    if first:
        size = split_heap_push(hf, hgv, pos, 0, s, h0, 0.0)

    while size > 0:
        if size > room:  # checked before the pop, so a resumed call continues exactly here
            return KernelCode.RUNNING, expansions, deferred, np.inf, size
        # the next node's targets (its level list) asked for before the pop's descent
        u = np.uint64(np.int64(hgv[1]))  # du, row: also the expansion's below (the pop leaves u's move)
        pm = (word[u] >> _MOVE_SHIFT) & np.uint64(255)
        row = nm if pm == 255 else np.int64(pm)
        du = delta[np.int64(u & np.uint64(255))]
        for k in range(nlvl[row]):
            v = u + du[lvl[row, k]]
            prefetch(word, v)
            prefetch(g, v * gs)
        u, fu, gu, size = split_heap_pop(hf, hgv, pos, size)
        wu = word[u]
        mu = wu & _MOVE_FIELD
        is_rest = wu >> _TAG_SHIFT == half_t  # its deferred rest (an open voxel's entry otherwise)
        if is_rest:
            word[u] = full_w | mu
            deferred += 1
        elif u == t:
            word[u] = full_w | mu
            return KernelCode.OK, expansions + 1, deferred, gu, size
        expansions += 1
        if expansions >= max_exp:
            return KernelCode.BUDGET, expansions, deferred, np.inf, size

        ux, uy, uz = brick_xyz(u, nbx, nby)
        any_blocked = False  # a clear voxel's block has no bit set: ``blocked`` is then not read
        if not (vclear[u >> np.uint64(6)] >> (u & np.uint64(63))) & np.uint64(1):
            any_blocked = read_block(bits, rw, ux, uy, uz, py, reach, row_dy, row_dz, blocked)
        in_start_col = ux == sx and uy == sy
        in_goal_col = ux == tx and uy == ty

        # the heading to the goal (reduced neighbourhood in open space)
        use_reduced = reduced and not any_blocked
        hx = float(tx - ux)
        hy = float(ty - uy)
        hz = tz - uz
        hnorm = math.sqrt(hx * hx + hy * hy) if use_reduced else 0.0
        if use_reduced and not is_rest:
            has_rest = (hz == 0 and (has_up or has_down)) or (hz > 0 and has_down) or (hz < 0 and has_up)
            if not has_rest:  # only the cone can drop a move: test them all
                for m in range(nm):
                    dz = mdz[m]
                    if dz != 0 and (hz == 0 or (dz > 0) != (hz > 0)):
                        has_rest = True
                    elif ((mdx[m] | mdy[m]) != 0 and hnorm > 0.0
                          and mdx[m] * hx + mdy[m] * hy < chn[m] * hnorm - 1e-9):
                        has_rest = True
            word[u] = (half_w if has_rest else full_w) | mu
        elif not is_rest:
            word[u] = full_w | mu

        # weights in force on the steps out of u (eq. 16 schedule)
        if linear:
            p = gu / c0 if c0 > 0.0 else 1.0
            p = min(1.0, max(0.0, p))
            au = a0 + (a1 - a0) * p
            bu = b0 + (b1 - b0) * p
        else:
            au = a0
            bu = b0
        gtu = gt[u * gs] if coupled else 0.0

        # the candidates, in move order: the level successor list in open air outside the
        # exempt columns; elsewhere the successors that pass the vertical rule and the sweep
        cm, nc = candidate_moves(row, any_blocked, in_start_col, in_goal_col, vert_anywhere, uz, take_top_z, succ,
                                 nsucc, lvl, nlvl, vert, mdz, blocked, req, nw, cand)

        # pass 1: the moves that relax (this round's, target neither expanded nor improved upon)
        na = 0
        for k in range(nc):
            m = cm[k]
            if use_reduced:
                dz = mdz[m]
                keep = True
                if dz != 0 and (hz == 0 or (dz > 0) != (hz > 0)):
                    keep = False
                elif (mdx[m] | mdy[m]) != 0 and hnorm > 0.0:
                    if mdx[m] * hx + mdy[m] * hy < chn[m] * hnorm - 1e-9:
                        keep = False
                if is_rest == keep:  # first round: kept moves only; rest round: the others
                    continue
            v = u + du[m]
            tv_ = word[v] >> _TAG_SHIFT
            tau = time_c[m]
            if coupled:  # only the time past the fleet's last arrival counts (eq. 10)
                tau = max(0.0, min(tau, gtu + tau - last_c))
            ng = gu + au * len_c[m] + bu * tau
            is_open = tv_ == open_t
            rel[na] = m
            relg[na] = ng
            na += np.int64((tv_ != half_t) & (tv_ != full_t) & (~is_open | (ng < g[v * gs])))

        # pass 2: push or improve them, in move order
        for k in range(na):
            m = rel[k]
            ng = relg[k]
            v = u + du[m]
            wv = word[v]
            g[v * gs] = ng
            ddx = tx - ux - mdx[m]
            ddy = ty - uy - mdy[m]
            ddz = tz - uz - mdz[m]
            tv = 0.0
            if coupled:
                tv = gtu + time_c[m]
                gt[v * gs] = tv
            if h_now:
                av = a0
                bv = b0
                pv = 0.0
                if linear:
                    pv = ng / c0 if c0 > 0.0 else 1.0
                    pv = min(1.0, max(0.0, pv))
                    av = a0 + (a1 - a0) * pv
                    bv = b0 + (b1 - b0) * pv
                nf = ng + _h_now8(ddx, ddy, ddz, llx, lly, llz, tlx, tly, tlz, x0_, y0_, z0_, x1_, y1_, z1_, fold_z,
                                  pv, av, bv, hw, coupled, tv, last_c)
            else:
                nf = ng + gauge_h8z(ddx, ddy, ddz, wx, wy, wz, fold_z)
                if coupled:
                    nf += wb * max(0.0, tv + gauge_h8z(ddx, ddy, ddz, tlx, tly, tlz, False) - last_c)
            mw = m << _MOVE_SHIFT
            if wv >> _TAG_SHIFT == open_t:
                word[v] = open_w | mw | (wv & POS_MASK)
                split_heap_update(hf, hgv, pos, size, v, nf, ng)
            else:
                word[v] = open_w | mw
                size = split_heap_push(hf, hgv, pos, size, v, nf, ng)

        if use_reduced and not is_rest and word[u] >> _TAG_SHIFT == half_t:
            # defer the rest of the neighbourhood (u's own entry now); a dead end restores it at once
            nf = fu + penalty if na > 0 else fu
            size = split_heap_push(hf, hgv, pos, size, u, nf, gu)
    return KernelCode.UNREACHABLE, expansions, deferred, np.inf, size


#: The exact kernel's per-voxel state word (uint64): ``tag << TAG_SHIFT | move << POS_BITS | pos``,
#: ``tag = 2 gen + closed`` (any other tag: unseen in this query), ``move`` the move that
#: reached the voxel (255 at the start), ``pos`` its heap position while it is open.
TAG_SHIFT = POS_BITS + 8
_TAG_SHIFT = np.uint64(TAG_SHIFT)
_MOVE_SHIFT = np.uint64(POS_BITS)
_MOVE_FIELD = np.uint64(255) << _MOVE_SHIFT
#: generations the word's 24-bit tag can tell apart before the words are cleared
WORD_GENS = (1 << (64 - TAG_SHIFT - 1)) - 1


@njit
def trace_word(t, word, nbx, nby, mdx, mdy, mdz):
    """Padded coordinates ``(n, 3)`` from the start to node ``t``, following the move field of
    each state word."""
    n = 1
    x, y, z = brick_xyz(t, nbx, nby)
    m = (word[t] >> _MOVE_SHIFT) & np.uint64(255)
    while m != 255:
        x -= mdx[m]
        y -= mdy[m]
        z -= mdz[m]
        m = (word[brick_node(x, y, z, nbx, nby)] >> _MOVE_SHIFT) & np.uint64(255)
        n += 1
    out = np.empty((n, 3), np.int64)
    x, y, z = brick_xyz(t, nbx, nby)
    for k in range(n - 1, -1, -1):
        out[k, 0] = x
        out[k, 1] = y
        out[k, 2] = z
        if k:
            m = (word[brick_node(x, y, z, nbx, nby)] >> _MOVE_SHIFT) & np.uint64(255)
            x -= mdx[m]
            y -= mdy[m]
            z -= mdz[m]
    return out


@njit
def lattice_exact_kernel(bits, rw, py, nbx, nby, s, t, max_exp, word, pos, gv, gen, hf, hgv, size, expansions,
                         delta, req, reach, row_dy, row_dz, len_c, mdx, mdy, mdz, vert, vert_anywhere, take_top_z,
                         W, wx, wy, wz, succ, nsucc, lvl, nlvl, vclear, blocked, cand, rel):
    """Exact A* (length costs, eq. 6) from padded index ``s`` to ``t`` over a move set, resumable.

    The search :func:`lattice_kernel` makes with ``a = 1, b = 0``, full neighbourhood,
    with an indexed heap (decrease-key, :func:`~uavfire.planners.heap.split_heap_push`):
    each voxel is in the heap at most once, so the heap is the open set (on the large
    city lazy deletion kept 5.3 stale copies per expansion). A voxel has an 8-byte state
    word (tag, move, heap position) and, once reached, its ``g`` in ``gv`` (a neighbour's
    ``g`` read there, beside the neighbours', not in its heap entry: one more array, but
    no random heap read per open neighbour). Its targets' words and ``g`` are asked for
    (prefetch) before the pop that yields it; an expansion decides in a pass without
    branches on loaded values
    which moves relax, then pushes or decreases only those, in move order; where its own
    block is free (:func:`voxel_clear`) it reads no block and tests no sweep. Entries are
    ordered by ``f``, ties by the larger ``g``, as in every kernel here; which of several
    equal-key entries comes out first depends on the heap's layout, so at equal cost the
    path may differ from :func:`lattice_kernel`'s.

    Parameters
    ----------
    bits : uint64[:], rw : int
        Padded occupancy bitset and its words per row (:func:`occupancy_bits`).
    py : int
        Padded y extent.
    nbx, nby : int
        Bricks per row and per layer (:func:`brick_node`).
    s, t : int
        Start and goal nodes.
    max_exp : int
        Expansion budget.
    word : uint64[:]
        Per-voxel state words (:data:`TAG_SHIFT`); words of other generations are unseen.
    pos : uint32[:]
        ``word`` as uint32: the heap writes positions into the words' low halves
        (:func:`~uavfire.planners.heap.split_heap_push`).
    gv : float64[:]
        Per-voxel ``g`` (valid where the word says open or closed in this generation).
    gen : int
        This query's generation (below :data:`WORD_GENS`).
    hf, hgv : float64[:]
        The heap (:func:`~uavfire.planners.heap.split_heap_new`: ``f`` per slot, ``(g, node)``
        per slot), never grown here: when fewer than one expansion's worth of entries is
        left the kernel returns ``RUNNING``; the caller grows it
        (:func:`~uavfire.planners.heap.split_heap_grow`) and calls again.
    size, expansions : int
        0, 0 to start; the returned values to resume after ``RUNNING``.
    delta : uint64[256, m]
        Node offset of each move per local position in a brick (:func:`brick_deltas`).
    req : uint64[m, w]
        Block bits each move needs free.
    reach : int, row_dy, row_dz : int64[k]
        The block's half-width and the ``(dy, dz)`` of each of its rows (:func:`read_block`).
    len_c : float64[m]
        Length of each move (cells).
    mdx, mdy, mdz : int64[m]
        Move components.
    vert : bool[m]
        Pure vertical moves.
    vert_anywhere : bool
        Vertical moves legal everywhere (hover-climb option).
    take_top_z : int
        Highest padded layer a vertical move may reach in the start's column.
    W : float64[k, 3]
        Folded vertices of the length gauge (:func:`gauge`, ``fold_z``), times the
        heuristic weight.
    wx, wy, wz : float64[8 j]
        The same as rows (:func:`gauge_lanes`), for :func:`gauge_h8`.
    succ : uint64[m + 1, m], nsucc : int64[m + 1]
        The moves that may follow move ``k`` under the yaw limit (eq. 14), in move
        order: ``succ[k, :nsucc[k]]`` (:meth:`LatticeTables.successors`); row ``m``
        is the start's (every move). A list, not a test per move: at 90 deg the
        limit drops 21 of 50 moves.
    lvl : uint64[m + 1, m], nlvl : int64[m + 1]
        ``succ`` without the vertical moves (:meth:`LatticeTables.level_successors`;
        with ``vert_anywhere``, ``succ`` itself): the candidates of an expansion in open
        air outside the exempt columns, which need no test.
    vclear : uint64[bricks * 4]
        Nodes whose own block is free (:func:`voxel_clear`, a bit a node): an expansion
        there skips the block read (its sweeps cannot meet a blocked voxel).
    blocked : uint64[w], cand, rel : uint64[m]
        Scratch: the block bits of an expansion, its legal moves, the moves it relaxes.

    Returns
    -------
    code, expansions, cost, size
        ``cost`` in cells; ``size`` the heap entries in use (to resume after ``RUNNING``).

    Notes
    -----
    eq. 6 (length), eq. 13 (pitch, by the move set), eq. 14 (yaw, by ``turn_ok``).
    """
    # borrowed views (uavfire._numba.borrowed): the caller holds every array for the whole call,
    # and the row views and helper calls of each expansion then count no references
    bits, word, pos, gv, hf, hgv = borrowed(bits), borrowed(word), borrowed(pos), borrowed(gv), borrowed(hf), borrowed(hgv)
    delta, req, row_dy, row_dz, len_c = borrowed(delta), borrowed(req), borrowed(row_dy), borrowed(row_dz), borrowed(len_c)
    mdx, mdy, mdz, vert, W = borrowed(mdx), borrowed(mdy), borrowed(mdz), borrowed(vert), borrowed(W)
    wx, wy, wz = borrowed(wx), borrowed(wy), borrowed(wz)
    succ, nsucc, lvl, nlvl, vclear = borrowed(succ), borrowed(nsucc), borrowed(lvl), borrowed(nlvl), borrowed(vclear)
    blocked, cand, rel = borrowed(blocked), borrowed(cand), borrowed(rel)
    nm = delta.shape[1]
    nw = req.shape[1]
    open_t = np.uint64(2 * gen)
    closed_t = open_t + np.uint64(1)
    open_w = open_t << _TAG_SHIFT
    closed_w = closed_t << _TAG_SHIFT
    s = np.uint64(s)
    t = np.uint64(t)
    tx, ty, tz = brick_xyz(t, nbx, nby)
    sx, sy, sz = brick_xyz(s, nbx, nby)
    room = hgv.shape[0] // 2 - nm
    if size == 0 and expansions == 0:
        word[s] = open_w | (np.uint64(255) << _MOVE_SHIFT)
        gv[s] = 0.0
        size = split_heap_push(hf, hgv, pos, 0, s, gauge_h(tx - sx, ty - sy, tz - sz, W, True), 0.0)

    while size > 0:
        if size > room:  # checked before the pop, so a resumed call continues exactly here
            return KernelCode.RUNNING, expansions, np.inf, size
        # The next node is the heap's root: its targets' words and g are asked for before the
        # pop's descent, whose misses they then overlap (the moves of its level list: the
        # candidates of all but the expansions in the exempt columns)
        u = np.uint64(np.int64(hgv[1]))  # du, row: also the expansion's below (the pop leaves u's move)
        pm = (word[u] >> _MOVE_SHIFT) & np.uint64(255)
        row = nm if pm == 255 else np.int64(pm)
        du = delta[np.int64(u & np.uint64(255))]
        for k in range(nlvl[row]):
            v = u + du[lvl[row, k]]
            prefetch(word, v)
            prefetch(gv, v)
        u, _fu, gu, size = split_heap_pop(hf, hgv, pos, size)
        wu = word[u]
        word[u] = closed_w | (wu & _MOVE_FIELD)
        if u == t:
            return KernelCode.OK, expansions + 1, gu, size
        expansions += 1
        if expansions >= max_exp:
            return KernelCode.BUDGET, expansions, np.inf, size

        ux, uy, uz = brick_xyz(u, nbx, nby)
        any_blocked = False
        if not (vclear[u >> np.uint64(6)] >> (u & np.uint64(63))) & np.uint64(1):
            any_blocked = read_block(bits, rw, ux, uy, uz, py, reach, row_dy, row_dz, blocked)
        in_start_col = ux == sx and uy == sy
        in_goal_col = ux == tx and uy == ty
        # offsets to the goal from u: the heuristic of a target is W . (these minus the move)
        ddx = tx - ux
        ddy = ty - uy
        ddz = tz - uz

        # The candidate moves, in move order. In open air outside the exempt columns (most
        # expansions) they are the successor list without the vertical moves, as they are;
        # elsewhere the legal ones are picked out first (vertical rule, swept block).
        cm, nc = candidate_moves(row, any_blocked, in_start_col, in_goal_col, vert_anywhere, uz, take_top_z, succ,
                                 nsucc, lvl, nlvl, vert, mdz, blocked, req, nw, cand)

        # Two passes over the candidates. The first decides, without a branch on any loaded
        # value, which targets a move relaxes (not closed, new or improved) and keeps those
        # moves in order; the second pushes or decreases them (6.5 of 29 an expansion on the
        # large city). In one branchy pass each word and heap read waited behind the
        # mispredicted tests of the move before it (perf: 30 % of the search on those two
        # loads). A relaxation changes only its own target's word, g and heap entry (the heap
        # moves other entries, not their g), so the first pass decides as the one pass did.
        na = 0
        for k in range(nc):
            m = cm[k]
            v = u + du[m]
            tv = word[v] >> _TAG_SHIFT
            is_open = tv == open_t
            # read whatever the target's state (a select made a branch, mispredicted half the time);
            # used only when it is open. A target that is not closed gets its g written when it
            # is relaxed, so the read maps no page the search would not touch anyway
            rel[na] = m
            na += np.int64((tv != closed_t) & (~is_open | (gu + len_c[m] < gv[v])))
        for k in range(na):
            m = rel[k]
            ng = gu + len_c[m]
            v = u + du[m]
            wv = word[v]
            mw = m << _MOVE_SHIFT
            nf = ng + gauge_h8(ddx - mdx[m], ddy - mdy[m], ddz - mdz[m], wx, wy, wz)
            gv[v] = ng
            if wv >> _TAG_SHIFT == open_t:
                word[v] = open_w | mw | (wv & POS_MASK)
                split_heap_decrease(hf, hgv, pos, v, nf, ng)
            else:
                word[v] = open_w | mw
                size = split_heap_push(hf, hgv, pos, size, v, nf, ng)
    return KernelCode.UNREACHABLE, expansions, np.inf, size


#: :meth:`LatticeTables.successors` per move set (identity-keyed: MoveSet has eq=False) and yaw limit
_SUCCESSORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: :class:`LatticeTables`' per-move tables per move set (identity-keyed): the block rows and move
#: components, and :func:`brick_deltas` per brick-row shape ``(nbx, nby)``, at most DELTA_MEMO of them
_MOVE_TABLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
DELTA_MEMO = 256
#: the shared all-zero clear table of box tables (:meth:`LatticeTables.box`; the kernels only read it)
_ZERO_CLEAR = [np.zeros(0, np.uint64)]


def _zero_clear(n_words: int) -> np.ndarray:
    """A read-only all-zero clear table of ``n_words`` words (a view of one shared array, grown as needed)."""
    if _ZERO_CLEAR[0].shape[0] < n_words:
        z = np.zeros(max(n_words, 2 * _ZERO_CLEAR[0].shape[0]), np.uint64)
        z.flags.writeable = False
        _ZERO_CLEAR[0] = z
    return _ZERO_CLEAR[0][:n_words]


@njit
def box_bits(occ, x0, y0, z0, nx, ny, nz, pad, rw):
    """:func:`occupancy_bits` of the box ``occ[z0 : z0 + nz, y0 : y0 + ny, x0 : x0 + nx]`` padded by ``pad``
    (the layout and border of that function, everything outside the box blocked), without a
    box copy: uint64[(nz + 2 pad) (ny + 2 pad) rw]."""
    py = ny + 2 * pad
    pz = nz + 2 * pad
    px = nx + 2 * pad
    bits = np.empty(pz * py * rw, np.uint64)
    full = ~np.uint64(0)
    one = np.uint64(1)
    for z in range(pz):
        for y in range(py):
            base = (z * py + y) * rw
            for w in range(rw):
                bits[base + w] = full
            if pad <= z < pad + nz and pad <= y < pad + ny:
                zz = z0 + z - pad
                yy = y0 + y - pad
                for x in range(pad, px - pad):
                    if occ[zz, yy, x0 + x - pad] == 0:
                        bits[base + (x >> 6)] &= ~(one << np.uint64(x & 63))
    return bits


class LatticeTables:
    """The kernels' view of one (grid, move set): the occupancy bitset, the brick geometry
    of the per-voxel state and the per-move tables.

    ``pg`` (a padded uint8 copy of the grid, which :mod:`uavfire.planners.apf` reads) and
    the row-major offsets are made only when asked for: the lattice kernels need neither.
    """

    def __init__(self, grid, ms, shape=None):
        self.grid = grid
        self.ms = ms
        pad = ms.pad
        self.pad = pad
        nz, ny, nx = grid.shape if shape is None else shape
        self.px, self.py, self.pz = nx + 2 * pad, ny + 2 * pad, nz + 2 * pad
        self.nbx = -(-self.px // 8)
        self.nby = -(-self.py // 8)
        self.nbz = -(-self.pz // 4)
        #: nodes of the brick grid (the per-voxel arrays' length)
        self.n_nodes = self.nbx * self.nby * self.nbz * BRICK_VOXELS
        # the per-move tables depend on the move set (and the deltas on the brick rows) only:
        # worked out once per set, not per tables (an altitude-shift ramp builds tables per box)
        per_set = _MOVE_TABLES.setdefault(ms, {})
        if "rows" not in per_set:
            # the block's rows in bit order (MoveSet.block_bit): dy fastest, then dz
            bz, by, _bx = ms.block_shape
            ri = np.arange(bz * by, dtype=np.int64)
            per_set["rows"] = (np.ascontiguousarray(ri % by - ms.reach), np.ascontiguousarray(ri // by - ms.reach_z),
                               *(np.ascontiguousarray(ms.moves[:, k]) for k in range(3)),
                               np.ascontiguousarray(ms.vertical))
        self.row_dy, self.row_dz, self.mdx, self.mdy, self.mdz, self.vert = per_set["rows"]
        key = (self.nbx, self.nby)
        if key not in per_set:
            if len(per_set) > DELTA_MEMO:
                per_set.clear()  # bounded: box shapes vary; the rows are made again below on the next miss
                per_set["rows"] = (self.row_dy, self.row_dz, self.mdx, self.mdy, self.mdz, self.vert)
            per_set[key] = brick_deltas(ms.moves, self.nbx, self.nby)
        self.delta = per_set[key]
        self.req = ms.required_words()
        self._turns: dict = {}

    @classmethod
    def box(cls, grid, ms, lo, hi) -> "LatticeTables":
        """The tables of the sub-box ``lo .. hi`` (voxels ``(x, y, z)``, inclusive) of ``grid``,
        everything outside it blocked: the search space of an altitude-shift ramp
        (:mod:`uavfire.fleet.deconflict`), made for each of thousands of small boxes.

        Its bitset is packed straight from the grid (:func:`box_bits`), not from a box
        grid copy through :func:`occupancy_bits`' cache, and its clear table
        (:attr:`vclear`) is empty: every expansion then reads its block, which finds no
        bit set exactly where :func:`voxel_clear` would have said clear, so the search
        (path, cost, expansions) is the same, without a pass over the box for a search of
        a few dozen expansions. ``grid`` stays the whole grid (its ``cell_m``); :attr:`pg`
        and the row-major offsets are not the box's and must not be asked for.
        """
        lo = [int(c) for c in lo]
        shape = (int(hi[2]) - lo[2] + 1, int(hi[1]) - lo[1] + 1, int(hi[0]) - lo[0] + 1)
        tb = cls(grid, ms, shape)
        tb.rw = (tb.px + 63) // 64 + 1  # as occupancy_bits: a spare word per row
        tb.bits = box_bits(grid.occ, lo[0], lo[1], lo[2], shape[2], shape[1], shape[0], tb.pad, tb.rw)
        tb.vclear = _zero_clear(tb.nbx * tb.nby * tb.nbz * 4)
        return tb

    @functools.cached_property
    def bits(self) -> np.ndarray:
        """The padded occupancy bitset (:func:`occupancy_bits`, cached per grid; APF never asks)."""
        return occupancy_bits(self.grid, self.pad)[0]

    @functools.cached_property
    def vclear(self) -> np.ndarray:
        """:func:`voxel_clear` of this grid and move set (made on first use, kept with the tables)."""
        return voxel_clear(self.bits, self.rw, self.px, self.py, self.pz, self.nbx, self.nby, self.nbz,
                           self.ms.reach, self.ms.reach_z)

    @functools.cached_property
    def rw(self) -> int:
        """Words per bitset row."""
        return occupancy_bits(self.grid, self.pad)[1]

    def node(self, v) -> int:
        """Node (brick index) of unpadded voxel ``v = (x, y, z)``: :func:`brick_node` in Python
        ints (a jitted call from Python cost more than the arithmetic, twice a query)."""
        pad = self.pad
        x, y, z = int(v[0]) + pad, int(v[1]) + pad, int(v[2]) + pad
        b = ((z >> 2) * self.nby + (y >> 3)) * self.nbx + (x >> 3)
        return (b << 8) | ((z & 3) << 6) | ((y & 7) << 3) | (x & 7)

    @property
    def pg(self):
        """The padded uint8 grid (built on first use, cached on the grid)."""
        return self.grid.padded_by(self.pad)

    @property
    def offsets_u(self) -> np.ndarray:
        """Row-major flat offset of each move on :attr:`pg` (uint64, two's complement)."""
        return self.ms.flat_offsets(self.px, self.py).view(np.uint64)

    @property
    def block_off_u(self) -> np.ndarray:
        """Row-major flat offset of each block bit on :attr:`pg` (uint64, two's complement)."""
        return self.ms.block_offsets(self.px, self.py).view(np.uint64)

    def turn_table(self, max_yaw_deg) -> np.ndarray:
        """``bool[m, m]``: move ``m`` may follow move ``k`` under a yaw limit (None: always).

        The turn is the angle between the moves' horizontal parts; a vertical move has
        no heading, so any move may follow it and it may follow any move.
        """
        key = None if max_yaw_deg is None or max_yaw_deg >= 180.0 else float(max_yaw_deg)
        if key not in self._turns:
            n = self.ms.n
            if key is None:
                self._turns[key] = np.ones((n, n), dtype=np.bool_)
            else:
                h = self.ms.moves[:, :2].astype(np.float64)
                norm = np.hypot(h[:, 0], h[:, 1])
                unit = np.divide(h, norm[:, None], out=np.zeros_like(h), where=norm[:, None] > 0)
                cos = np.clip(unit @ unit.T, -1.0, 1.0)
                ang = np.degrees(np.arccos(cos))
                ok = ang <= key + 1e-9
                ok[norm == 0, :] = True
                ok[:, norm == 0] = True
                self._turns[key] = np.ascontiguousarray(ok)
        return self._turns[key]

    def successors(self, max_yaw_deg):
        """``(succ, nsucc)``: :meth:`turn_table` as lists, ``succ[k, :nsucc[k]]`` the moves that may
        follow move ``k`` in move order; the extra last row (every move) is the start's.

        Worked out once per (move set, limit), not per tables: an altitude-shift ramp
        builds tables for its own small box each time."""
        key = None if max_yaw_deg is None or max_yaw_deg >= 180.0 else float(max_yaw_deg)
        per_set = _SUCCESSORS.setdefault(self.ms, {})
        if key not in per_set:
            ok = np.vstack([self.turn_table(max_yaw_deg), np.ones((1, self.ms.n), np.bool_)])
            succ = np.zeros(ok.shape, np.uint64)
            nsucc = ok.sum(axis=1).astype(np.int64)
            for k in range(ok.shape[0]):
                succ[k, : nsucc[k]] = np.flatnonzero(ok[k])
            per_set[key] = (succ, nsucc)
        return per_set[key]

    def level_successors(self, max_yaw_deg):
        """:meth:`successors` without the vertical moves, in the same order (the lists themselves
        when the model allows vertical moves anywhere): what may follow a move outside the
        exempt columns."""
        key = (None if max_yaw_deg is None or max_yaw_deg >= 180.0 else float(max_yaw_deg), "level")
        per_set = _SUCCESSORS.setdefault(self.ms, {})
        if key not in per_set:
            succ, nsucc = self.successors(max_yaw_deg)
            if self.ms.vertical_anywhere:
                per_set[key] = (succ, nsucc)
            else:
                lvl = np.zeros_like(succ)
                nlvl = np.zeros_like(nsucc)
                for k in range(succ.shape[0]):
                    row = succ[k, : nsucc[k]]
                    row = row[~self.ms.vertical[row.astype(np.int64)]]
                    lvl[k, : row.size] = row
                    nlvl[k] = row.size
                per_set[key] = (lvl, nlvl)
        return per_set[key]


class LatticeBuffers:
    """Per-voxel search state on one :class:`LatticeTables`' brick grid, reused across
    queries and reset by generation stamps in the state words (:func:`exact_words`,
    :func:`general_words`).

    Every array is made on first use by :func:`lazy_zeros` (pages mapped when touched,
    4 KB at a time), so a planner holds only what its kernel reads: exact A* its state
    ``word`` (uint64) and ``g``, the other searches their ``gword`` (the same layout,
    four tags a generation) and ``g``, or fleet-coupled ``ggt`` (``g`` and the flight time
    interleaved, two entries a voxel). Entries of other
    generations are stale (each kernel's own stamps say which ``g`` is this query's). The
    split heap (``heap``) is shared by both kernels: each query leaves it empty.
    """

    def __init__(self, tables: LatticeTables, n_nodes: int = 0):
        # weakly: a pool outlives its city (the ramp pool of uavfire.fleet.deconflict is
        # per move set, and the move sets are cached for the process), and a strong reference
        # kept the last city's planning grid and its padded copies (about 300 MB for `large`)
        # alive through a worker's later jobs
        self._grid = weakref.ref(tables.grid)
        self.pad = tables.pad
        self.n = max(tables.n_nodes, int(n_nodes))

    @property
    def grid(self):
        """The grid these buffers were made on, or None once it is gone (identity checks only)."""
        return self._grid()

    _DTYPES = {"g": np.float64}

    def __getattr__(self, name):
        if name in LatticeBuffers._DTYPES:
            return self.lazy(name, LatticeBuffers._DTYPES[name])
        raise AttributeError(name)

    def lazy(self, name: str, dtype, per_voxel: int = 1) -> np.ndarray:
        """The per-voxel array ``name`` (``per_voxel`` entries a voxel), zero (untouched pages) on first use."""
        arr = self.__dict__.get(name)
        if arr is None:
            arr = self.__dict__[name] = lazy_zeros(self.n * per_voxel, dtype)
        return arr

    def release(self) -> None:
        """Give the pages of the per-voxel arrays back to the system, and drop a grown heap.

        The arrays stay where they are and read as zeros again (``MADV_DONTNEED`` on their
        private anonymous mappings, :func:`lazy_zeros`); a zero word is no query's (every tag
        a kernel uses is at least 2), so the next query runs as on fresh arrays and maps
        only the pages it touches. Without it the pages a job's searches touched add up: from
        the grid origin the `large` city's floods cover most of the city box, and an improved
        A* job kept 1.46 GB resident (median of 20 seeds; seed 0 from the centre: 675 MB).
        """
        for name, arr in list(self.__dict__.items()):
            if name == "heap":
                if split_heap_cap(arr[1]) > EXACT_HEAP_START:
                    del self.__dict__["heap"]  # made again at its first size by the next query
                continue
            mm = getattr(getattr(arr, "base", None), "obj", None)
            if isinstance(mm, mmap.mmap) and hasattr(mmap, "MADV_DONTNEED"):
                mm.madvise(mmap.MADV_DONTNEED)


def lattice_buffers(tables: LatticeTables, n_nodes: int = 0) -> LatticeBuffers:
    """The per-voxel search state of :func:`lattice_kernel` and :func:`lattice_exact_kernel`
    on ``tables``' grid (:class:`LatticeBuffers`).

    ``n_nodes`` (more than the tables' own) makes a pool: the buffers then serve every
    tables of at most that many nodes (the kernels index only their own tables' nodes,
    and stale words are another generation's), e.g. the small boxes of
    :meth:`LatticeTables.box` one after another with one allocation.
    """
    return LatticeBuffers(tables, n_nodes)


def gauge(ms, costs, fold_z: bool = False) -> np.ndarray:
    """Folded vertices ``w`` (``w_x >= w_y >= 0``, and ``w_z >= 0`` with ``fold_z``) of
    ``{w : w . d_m <= costs_m}``, shape (k, 3).

    Each facet ``n . x = 1`` of the convex hull of the points ``d_m / costs_m`` is a
    vertex ``n`` of the polytope (polar duality; the moves surround the origin).
    """
    from scipy.spatial import ConvexHull

    pts = ms.moves.astype(np.float64) / np.asarray(costs, dtype=np.float64)[:, None]
    hull = ConvexHull(pts)
    # qhull facets: normal . x + offset = 0 with offset < 0 (origin inside)
    w = hull.equations[:, :3] / -hull.equations[:, 3:4]
    w = w[(w[:, 0] >= w[:, 1] - 1e-12) & (w[:, 1] >= -1e-12)]
    if fold_z:
        w = w[w[:, 2] >= -1e-12]
    return np.ascontiguousarray(np.unique(np.round(w, 12), axis=0))


_GAUGES: dict = {}
#: the exact search's length gauge and its lanes per move set (identity-keyed), for
#: :func:`_length_gauge`: no key bytes made per query (thousands of ramps a run)
_LENGTH_GAUGES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _length_gauge(ms):
    """``(W, lanes)``: :func:`cached_gauge` of the move lengths (``fold_z``) and its :func:`gauge_lanes`."""
    got = _LENGTH_GAUGES.get(ms)
    if got is None:
        W = cached_gauge(ms, ms.cells, True)
        got = _LENGTH_GAUGES[ms] = (W, gauge_lanes(W))
    return got


def cached_gauge(ms, costs, fold_z: bool) -> np.ndarray:
    """:func:`gauge`, kept for the process and on disk (:mod:`uavfire.planners.gauge_store`:
    a warm process loads the very array qhull gave, and never imports scipy.spatial)."""
    key = (ms.moves.tobytes(), np.asarray(costs, dtype=np.float64).tobytes(), fold_z)
    w = _GAUGES.get(key)
    if w is None:
        name = gauge_store.digest(gauge, ms.moves, costs, fold_z)
        w = gauge_store.load(name)
        if w is None:
            w = gauge(ms, costs, fold_z)
            gauge_store.save(name, w)
        _GAUGES[key] = w
    return w


def lattice_search(tables: LatticeTables, buf: LatticeBuffers, start, goal, uav, *, a0=1.0, b0=0.0,
                   a1=None, b1=None, h_weight=1.0, reduced=False, cone_deg=180.0, penalty_cells=0.0,
                   max_expansions=200_000_000, takeoff_top_z=None, last_arrival_s=-np.inf, t0_s=0.0,
                   max_yaw_deg=None, h_now=False):
    """Run :func:`lattice_kernel`; returns ``(code, expansions, deferred, cost, path_voxels)``.

    ``code`` is a :class:`~uavfire.planners.common.KernelCode`; ``buf`` the buffers of
    :func:`lattice_buffers` for ``tables``. ``cost`` is ``sum a(p) len_m + b(p) time_s`` of the path (metres and seconds, eq. 16);
    ``path_voxels`` is an ``(n, 3)`` array (None unless ``code`` is ``OK``). ``takeoff_top_z``
    is the highest layer a vertical climb in the start's column may reach (None: the
    whole column). ``last_arrival_s`` (absolute, with the flight starting at ``t0_s``)
    couples the time term to the fleet's last arrival (eq. 10): finite and ``b > 0``
    turn it on. ``max_yaw_deg`` keeps every turn between consecutive moves within the
    yaw limit (eq. 14); None: no limit. ``h_now`` weights the bounds still to go with the
    weights in force at each voxel (eq. 16 as written, :func:`lattice_kernel`) instead of
    the schedule's smallest.
    """
    pad = tables.pad  # the tables' own extent (a ramp's box tables are smaller than their grid)
    shape = (tables.px - 2 * pad, tables.py - 2 * pad, tables.pz - 2 * pad)
    for name, v in (("start", start), ("goal", goal)):
        # the kernels index without bounds checks: a voxel off the grid would read and write
        # outside the buffers (the planners check their problems first; this guards direct calls)
        if len(v) != 3 or not all(0 <= int(c) < n for c, n in zip(v, shape)):
            raise ValueError(f"lattice_search: {name} {tuple(v)} is outside the grid (x, y, z) < {shape}")
    ms = tables.ms
    cell = tables.grid.cell_m
    top = (tables.pz - 1) if takeoff_top_z is None else int(takeoff_top_z) + tables.pad
    if (a0 == 1.0 and b0 == 0.0 and a1 is None and b1 is None and h_weight == 1.0 and not reduced and not h_now):
        # exact A* (length costs): the decrease-key kernel
        code, exp, cost, path = _exact_search(tables, buf, start, goal, top, int(max_expansions), max_yaw_deg)
        return code, exp, 0, cost * cell, path
    linear = a1 is not None or b1 is not None
    a1 = a0 if a1 is None else a1
    b1 = b0 if b1 is None else b1
    # Costs per cell edge (metres / cell_m, seconds / cell_m): with a = 1, b = 0 the sums
    # are the plain move lengths, so equal costs tie exactly and the tie-break holds.
    len_c = ms.cells.copy()
    time_c = uav.move_times_s(ms.moves)  # offsets in cells: seconds / cell_m (the envelope of eq. 8-9)
    a_h, b_h = min(a0, a1), min(b0, b1)
    coupled = bool(np.isfinite(last_arrival_s)) and max(b0, b1) > 0.0
    # each step costs at least its cheaper end of the schedule (a, b are linear in progress)
    step_lo = np.minimum(a0 * len_c + b0 * time_c, a1 * len_c + b1 * time_c)
    if coupled:  # the distance part alone, plus the coupled time bound in the kernel
        step_lo = a_h * len_c
    # length-only costs are the same up and down: fold z (half the vertices to test)
    fold_z = coupled or max(b0, b1) == 0.0
    W = cached_gauge(ms, step_lo, fold_z) * float(h_weight) if step_lo.max() > 0 else np.zeros((1, 3))
    dd = np.subtract(goal, start)
    c0 = float(gauge_h(int(dd[0]), int(dd[1]), int(dd[2]), W, fold_z)) / float(h_weight)
    Wt = cached_gauge(ms, time_c, False)
    if h_now:
        Wl = cached_gauge(ms, len_c, True)
        W0 = cached_gauge(ms, a0 * len_c + b0 * time_c, fold_z)
        W1 = cached_gauge(ms, a1 * len_c + b1 * time_c, fold_z) if linear else W0
    else:
        Wl = W0 = W1 = np.zeros((1, 3))
    wb = float(h_weight) * b_h
    last_c = (float(last_arrival_s) - float(t0_s)) / cell if coupled else 0.0
    if coupled:  # g and the flight time interleaved: node v's at 2 v and 2 v + 1 (one cache line)
        g2 = buf.lazy("ggt", np.float64, 2)
        g, gt, gs = g2, g2[1:], 2
    else:
        g, gt, gs = buf.g, np.zeros(1), 1
    # one level cell of cost at the cheaper end of the schedule
    penalty = penalty_cells * h_weight * min(a0 + b0 / uav.cruise_mps, a1 + b1 / uav.cruise_mps)
    word, gen = general_words(buf)
    hf, hgv = _heap_of(buf, ms)
    tb = tables
    succ, nsucc = tables.successors(max_yaw_deg)
    lvl, nlvl = tables.level_successors(max_yaw_deg)
    blocked, cand, rel, relg, chn = _general_scratch(buf, tb.req.shape[1], ms.n)
    W8, Wt8, Wl8, W08, W18 = (gauge_lanes(x) for x in (W, Wt, Wl, W0, W1))  # gauge_h8z's rows
    s, t = tb.node(start), tb.node(goal)
    size = exp = deferred = 0
    while True:
        code, exp, deferred, cost, size = lattice_kernel(
            tb.bits, tb.rw, tb.py, tb.nbx, tb.nby, s, t, int(max_expansions), word, word.view(np.uint32), g, gen,
            hf, hgv, size, exp, deferred, tb.delta, tb.req, ms.reach, tb.row_dy, tb.row_dz, len_c, time_c, tables.mdx,
            tables.mdy, tables.mdz, tables.vert, bool(ms.vertical_anywhere), top, W8, fold_z, float(a0), float(b0),
            float(a1), float(b1), bool(linear), c0, bool(reduced), math.cos(math.radians(cone_deg)), float(penalty),
            coupled, last_c, Wt8, wb, gt, gs, succ, nsucc, lvl, nlvl, bool(h_now), Wl8, W08, W18, float(h_weight),
            tb.vclear, blocked, cand, rel, relg, chn,
        )
        if code != _RUNNING:
            break
        hf, hgv = split_heap_grow(hf, hgv, size, split_heap_cap(hgv))  # heap full: double it, resume
    split_heap_clear(hf, size)  # the entries left at the goal: the next query starts empty
    buf.heap = hf, hgv
    code = KernelCode(code)
    path = None
    if code == KernelCode.OK:
        path = trace_word(np.uint64(t), word, tb.nbx, tb.nby, tb.mdx, tb.mdy, tb.mdz) - tb.pad
    return code, exp, deferred, cost * cell, path


def _general_scratch(buf: LatticeBuffers, nw: int, nm: int):
    """:func:`lattice_kernel`'s scratch (block words, candidate and relaxed moves and their ``g``,
    the cone norms), kept with the buffers."""
    sc = buf.__dict__.get("gscratch")
    if sc is None or sc[0].shape[0] != nw or sc[1].shape[0] != nm:
        sc = buf.__dict__["gscratch"] = (np.zeros(nw, np.uint64), np.zeros(nm, np.uint64), np.zeros(nm, np.uint64),
                                         np.zeros(nm), np.zeros(nm))
    return sc


#: Heap entries an exact search starts with; doubled (outside the kernel) when a query needs more.
EXACT_HEAP_START = 1 << 16


def _stamped_words(buf: LatticeBuffers, name: str, gens: int):
    """The uint64 state words ``name`` on ``buf`` (zero on first use) and this query's
    generation, kept in ``buf.<name>_gen``: the words are cleared and the count restarts at 1
    before it would reach ``gens`` (what the words' tags can tell apart)."""
    word = buf.__dict__.get(name)
    if word is None:
        word = buf.lazy(name, np.uint64)
        setattr(buf, f"{name}_gen", 0)
    gen = getattr(buf, f"{name}_gen") + 1
    if gen >= gens:
        word[:] = 0
        gen = 1
    setattr(buf, f"{name}_gen", gen)
    return word, gen


def exact_words(buf: LatticeBuffers):
    """The exact kernel's state words on ``buf`` and this query's generation (their own,
    :data:`WORD_GENS`; :func:`_stamped_words`)."""
    return _stamped_words(buf, "word", WORD_GENS)


#: generations :func:`lattice_kernel`'s words tell apart (four tags a generation) before they are cleared
GWORD_GENS = (1 << (64 - TAG_SHIFT - 2)) - 1


def general_words(buf: LatticeBuffers):
    """:func:`lattice_kernel`'s state words on ``buf`` and this query's generation: an array
    apart from the exact kernel's ``word`` (its tags count four states a generation, the
    exact kernel's two), with its own generations (:data:`GWORD_GENS`; :func:`_stamped_words`)."""
    return _stamped_words(buf, "gword", GWORD_GENS)


def _heap_of(buf: LatticeBuffers, ms) -> tuple[np.ndarray, np.ndarray]:
    """The split heap kept with ``buf`` (empty between queries), made on first use."""
    heap = buf.__dict__.get("heap")
    if heap is None:  # a small box (an altitude-shift ramp) needs no 64k entries
        heap = split_heap_new(min(EXACT_HEAP_START, max(ms.n + 2, buf.n)))
    return heap


_RUNNING = int(KernelCode.RUNNING)


def _exact_search(tables: LatticeTables, buf: LatticeBuffers, start, goal, top: int, max_exp: int, max_yaw_deg):
    """:func:`lattice_exact_kernel` on ``tables``; returns ``(code, expansions, cost_cells, path_voxels)``."""
    ms, tb = tables.ms, tables
    word, gen = exact_words(buf)
    hf, hgv = _heap_of(buf, ms)
    W, wl = _length_gauge(ms)
    succ, nsucc = tables.successors(max_yaw_deg)
    lvl, nlvl = tables.level_successors(max_yaw_deg)
    # the kernel's scratch (a block, the candidate and relaxed moves), kept with the buffers:
    # the block words hold whatever block was read last, this query's or an earlier one's
    scratch = buf.__dict__.get("scratch")
    if scratch is None or scratch[0].shape[0] != tb.req.shape[1] or scratch[1].shape[0] != ms.n:
        scratch = buf.__dict__["scratch"] = (np.zeros(tb.req.shape[1], np.uint64), np.zeros(ms.n, np.uint64),
                                             np.zeros(ms.n, np.uint64))
    blocked, cand, rel = scratch
    s, t = tb.node(start), tb.node(goal)
    size = exp = 0
    while True:
        code, exp, cost, size = lattice_exact_kernel(
            tb.bits, tb.rw, tb.py, tb.nbx, tb.nby, s, t, max_exp, word, word.view(np.uint32), buf.g, gen, hf, hgv, size,
            exp,
            tb.delta, tb.req,
            ms.reach, tb.row_dy, tb.row_dz, ms.cells, tb.mdx, tb.mdy, tb.mdz, tb.vert,
            bool(ms.vertical_anywhere), top, W, wl[0], wl[1], wl[2], succ, nsucc, lvl, nlvl, tb.vclear, blocked, cand,
            rel)
        if code != _RUNNING:
            break
        hf, hgv = split_heap_grow(hf, hgv, size, split_heap_cap(hgv))  # heap full: double it, resume
    split_heap_clear(hf, size)  # the entries left at the goal: the next query starts empty
    buf.heap = hf, hgv
    code = KernelCode(code)
    path = None
    if code == KernelCode.OK:
        path = trace_word(np.uint64(t), word, tb.nbx, tb.nby, tb.mdx, tb.mdy, tb.mdz) - tb.pad
    return code, exp, cost, path


#: a planner's query that expanded at least this many states releases its buffers' pages after it
#: (:meth:`LatticeBuffers.release`): queries from the city centre rarely do, from the grid origin most
RELEASE_EXPANSIONS = 500_000
#: ... when the process is resident beyond this (MiB): a release costs the next queries their page faults
RELEASE_RSS_MB = 700.0


class LatticeSearcher:
    """Tables and buffers for one (grid, move set), kept across a planner's queries."""

    def __init__(self):
        self._tables: LatticeTables | None = None
        self._buf: LatticeBuffers | None = None

    def run(self, problem, **kw):
        """:func:`lattice_search` on ``problem`` (its motion, start, goal, UAV, take-off column)."""
        ms, grid = problem.motion, problem.grid
        if self._tables is None or self._tables.grid is not grid or self._tables.ms is not ms:
            self._tables = LatticeTables(grid, ms)
        if self._buf is None or self._buf.grid is not grid or self._buf.pad != ms.pad:
            self._buf = None  # drop the old buffers before allocating new ones
            self._buf = lattice_buffers(self._tables)
        out = lattice_search(self._tables, self._buf, problem.start, problem.goal, problem.uav,
                             takeoff_top_z=problem.takeoff_top_z, t0_s=problem.t0_s,
                             max_yaw_deg=problem.uav.max_yaw_deg, **kw)
        if out[1] >= RELEASE_EXPANSIONS and (rss_mb() or 0.0) > RELEASE_RSS_MB:
            # the floods' pages add up; give them back, and the next query maps its own
            self._buf.release()
        return out
