"""RRT* in continuous coordinates inside the voxel grid, with an anytime cost trace.

The first solution comes from a cost-bounded RRT-Connect (:func:`_connect_chunk`: a tree
from the start with its take-off shaft, a tree from the goal with its column, samples
from the informed set of a rising cost bound); its path, shortcut, seeds the RRT* tree,
which refines it with informed sampling (:func:`_rrt_chunk`). Stations other UAVs hold
are obstacles (:func:`held_voxels`). docs/planners.md has the measurements.

On a lattice motion model (``pitch_limited``, :mod:`uavfire.motion`) the nodes are
snapped to voxel centres and every edge must also obey the pitch limit (eq. 13; pure
vertical edges only in the take-off and goal columns), so the delivered path is the
node voxels, each pair a legal straight segment; see :func:`_pitch_ok`.

Positions are in cell units: voxel ``(i, j, k)`` is the box ``[i, i+1) x [j, j+1) x
[k, k+1)``, so a voxel's centre is ``(i + 0.5, j + 0.5, k + 0.5)``. The tree lives in
flat arrays; nearest and near-neighbour queries go through a uniform bucket grid
(spatial hash) with bucket edge = the steering step (coarser on huge grids, at most ~32k
buckets), so a near query reads at most 8 buckets and a nearest query reads rings of buckets until no closer node can exist.

A segment is collision-free when no blocked voxel's closed box touches it
(:func:`_traverse`, a 3D DDA that also checks every voxel around an edge or corner
it crosses exactly, and both sides of a face plane it runs along): no corner cutting.
The delivered voxel path is the DDA's voxel chain along the final polyline, with
axis staircases merged into legal diagonal moves; every step is a legal 26-move.

The rewiring radius is Karaman & Frazzoli's (2011) ``r(n) = min(gamma (ln n / n)^(1/3), eta)``
with ``gamma = gamma_factor * 2 (1 + 1/3)^(1/3) (mu_free / zeta_3)^(1/3)``. The cost is
path length (eq. 6). Budgets: ``max_iterations`` and ``time_budget_s``; the kernel
runs in chunks so the wall-clock budget is checked between chunks.
"""

from __future__ import annotations

import math
import time
import weakref

import numpy as np

from uavfire._numba import njit
from uavfire.grid import MOVE_REQUIRED, VoxelGrid
from uavfire.planners.astar import AStar
from uavfire.planners.apf import sparse_components
from uavfire.planners.common import config_or_kwargs, converge_iteration
from uavfire.problem import PlanResult, Problem, Status, finish_path, is_lattice
from uavfire.validity import turn_ok, yaw_cos
from uavfire.planners.configs import MAX_BUDGET_S, MAX_ITERATIONS, RRTStarConfig  # noqa: F401 - re-exported

_EPS = 1e-9
_NOCHAIN = np.empty(0, np.int64)
_BIG = 1e300


# -- kernels -------------------------------------------------------------------------


@njit
def _rand(rng):
    """splitmix64 step on ``rng[0]``; a float in [0, 1)."""
    rng[0] += np.uint64(0x9E3779B97F4A7C15)
    z = rng[0]
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return np.float64(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit
def _axis_init(p, d):
    """DDA set-up along one axis: ``(lo, hi, step, t_max, t_delta)``.

    A static axis (``d == 0``) on a face plane touches the voxels on both sides
    (``lo < hi``). A moving axis starting on a face plane gets a crossing at t = 0,
    so the voxels on both sides are checked.
    """
    f = math.floor(p)
    fi = np.int64(f)
    if d == 0.0:
        if p - f < _EPS:
            return fi - 1, fi, 0, _BIG, _BIG
        if f + 1.0 - p < _EPS:
            return fi, fi + 1, 0, _BIG, _BIG
        return fi, fi, 0, _BIG, _BIG
    td = 1.0 / abs(d)
    if d > 0.0:
        if p - f < _EPS:
            return fi - 1, fi - 1, 1, 0.0, td
        if f + 1.0 - p < _EPS:
            return fi, fi, 1, 0.0, td
        return fi, fi, 1, (f + 1.0 - p) / d, td
    if p - f < _EPS:
        return fi, fi, -1, 0.0, td
    if f + 1.0 - p < _EPS:
        return fi + 1, fi + 1, -1, 0.0, td
    return fi, fi, -1, (p - f) / (-d), td


@njit
def _held(blk, v):
    """Whether padded voxel index ``v`` is in the sorted array ``blk`` (binary search)."""
    if blk.size == 0 or v < blk[0] or v > blk[-1]:
        return False
    i = np.searchsorted(blk, v)
    return i < blk.size and blk[i] == v


@njit
def _box_free(occ, px, py, x0, x1, y0, y1, z0, z1, blk):
    """Whether every voxel of the inclusive (unpadded) index box is free and not in ``blk``
    (sorted padded indices of voxels held by other UAVs, :func:`held_voxels`; empty: none)."""
    for z in range(z0, z1 + 1):
        for y in range(y0, y1 + 1):
            base = px * ((y + 1) + py * (z + 1))
            for x in range(x0, x1 + 1):
                if occ[base + x + 1] != 0:
                    return False
                if blk.size and _held(blk, base + x + 1):
                    return False
    return True


@njit
def _traverse(occ, px, py, x0, y0, z0, x1, y1, z1, chain, n, blk):
    """Check segment ``p0 -> p1`` (cell units) and optionally record its voxels.

    Parameters
    ----------
    occ : uint8[:]
        Padded occupancy (the border is blocked, so a segment touching the grid's
        outer faces is blocked).
    px, py : int
        Padded extents.
    x0, y0, z0, x1, y1, z1 : float
        End points in cell units, inside ``[0, n]`` on every axis.
    chain : int64[:]
        Output buffer of padded voxel indices (size 0: do not record).
    n : int
        Entries already in ``chain``.
    blk : int64[:]
        Sorted padded indices of further voxels to treat as blocked (:func:`held_voxels`).

    Returns
    -------
    free : bool
        No blocked voxel's closed box touches the segment.
    n : int
        Entries in ``chain`` after recording (consecutive voxels are 26-neighbours
        whose move is legal: crossings of an edge or corner check the whole box).
    """
    record = chain.shape[0] > 0
    xl, xh, sx, tx, dx = _axis_init(x0, x1 - x0)
    yl, yh, sy, ty, dy = _axis_init(y0, y1 - y0)
    zl, zh, sz, tz, dz = _axis_init(z0, z1 - z0)
    if not _box_free(occ, px, py, xl, xh, yl, yh, zl, zh, blk):
        return False, n
    if record:
        chain[n] = (xl + 1) + px * ((yl + 1) + py * (zl + 1))
        n += 1
    while True:
        tmin = min(tx, min(ty, tz))
        if tmin > 1.0 + _EPS:
            return True, n
        bx0, bx1, by0, by1, bz0, bz1 = xl, xh, yl, yh, zl, zh
        lim = tmin + _EPS
        if tx <= lim:
            bx0 = min(xl, xl + sx)
            bx1 = max(xl, xl + sx)
            xl += sx
            xh += sx
            tx += dx
        if ty <= lim:
            by0 = min(yl, yl + sy)
            by1 = max(yl, yl + sy)
            yl += sy
            yh += sy
            ty += dy
        if tz <= lim:
            bz0 = min(zl, zl + sz)
            bz1 = max(zl, zl + sz)
            zl += sz
            zh += sz
            tz += dz
        if not _box_free(occ, px, py, bx0, bx1, by0, by1, bz0, bz1, blk):
            return False, n
        if record:
            chain[n] = (xl + 1) + px * ((yl + 1) + py * (zl + 1))
            n += 1


@njit
def _segment_free(occ, px, py, x0, y0, z0, x1, y1, z1, blk):
    """Whether segment ``p0 -> p1`` (cell units) touches no blocked voxel and no voxel of
    ``blk`` (sorted padded indices, :func:`held_voxels`; an empty array: none).
    """
    return _traverse(occ, px, py, x0, y0, z0, x1, y1, z1, blk[:0], 0, blk)[0]


@njit
def _bucket(bs, nbx, nby, nbz, x, y, z):
    """Bucket coordinates ``(bx, by, bz)`` of point ``(x, y, z)`` (cells), clamped into the grid."""
    return (min(max(np.int64(x / bs), 0), nbx - 1), min(max(np.int64(y / bs), 0), nby - 1),
            min(max(np.int64(z / bs), 0), nbz - 1))


@njit
def _hash_insert(bhead, bnext, bbox, nbx, nby, nbz, bs, k, x, y, z):
    """Put node ``k`` at ``(x, y, z)`` into its bucket's list and grow the occupied-bucket box ``bbox``.

    ``bbox = [xlo, ylo, zlo, xhi, yhi, zhi]`` (bucket coordinates, inclusive) bounds every
    bucket holding a node, so a nearest query never reads rings outside it.
    """
    bx, by, bz = _bucket(bs, nbx, nby, nbz, x, y, z)
    b = bx + nbx * (by + nby * bz)
    bnext[k] = bhead[b]
    bhead[b] = k
    bbox[0] = min(bbox[0], bx)
    bbox[1] = min(bbox[1], by)
    bbox[2] = min(bbox[2], bz)
    bbox[3] = max(bbox[3], bx)
    bbox[4] = max(bbox[4], by)
    bbox[5] = max(bbox[5], bz)


@njit
def _hash_clear(bhead, pos, n, nbx, nby, nbz, bs):
    """Empty the buckets of nodes ``0 .. n - 1`` (``bhead`` all -1 again, for the next query)."""
    for k in range(n):
        bx, by, bz = _bucket(bs, nbx, nby, nbz, pos[k, 0], pos[k, 1], pos[k, 2])
        bhead[bx + nbx * (by + nby * bz)] = -1


def _room(trace: np.ndarray, n: int) -> np.ndarray:
    """``trace`` (inf past what is written), at least ``n`` long: doubled when short."""
    if n <= trace.size:
        return trace
    out = np.full(max(n, 2 * trace.size), np.inf)
    out[:trace.size] = trace
    return out

def empty_bbox() -> np.ndarray:
    """An occupied-bucket box holding no bucket (:func:`_hash_insert` grows it)."""
    return np.array([2**62, 2**62, 2**62, -1, -1, -1], np.int64)


@njit
def _scan_bucket(pos, bhead, bnext, b, qx, qy, qz, best, bd2):
    j = bhead[b]
    while j >= 0:
        ex = pos[j, 0] - qx
        ey = pos[j, 1] - qy
        ez = pos[j, 2] - qz
        d2 = ex * ex + ey * ey + ez * ez
        if d2 < bd2:
            bd2 = d2
            best = j
        j = bnext[j]
    return best, bd2


@njit
def _nearest(pos, bhead, bnext, nbx, nby, nbz, bs, qx, qy, qz, bbox):
    """Nearest tree node to ``q`` by rings of buckets around q's bucket.

    Ring ``k`` is the buckets at Chebyshev bucket distance ``k`` from q's; only its part
    inside the occupied-bucket box ``bbox`` (:func:`_hash_insert`) is read, and the rings
    before the box are skipped, so a query far from a young tree costs the box's face,
    not every empty bucket of a 100 M voxel city. After ring ``k`` the search stops once
    the best distance is at most ``k`` bucket edges: every node in ring ``k + 1`` or
    beyond is farther. Returns ``(-1, inf)`` for an empty tree.
    """
    if bbox[3] < 0:
        return -1, np.inf
    cx, cy, cz = _bucket(bs, nbx, nby, nbz, qx, qy, qz)
    x0, y0, z0, x1, y1, z1 = bbox[0], bbox[1], bbox[2], bbox[3], bbox[4], bbox[5]
    # Chebyshev distance from q's bucket to the box (first ring that meets it) and to its far corner
    k0 = max(max(x0 - cx, cx - x1), max(max(y0 - cy, cy - y1), max(max(z0 - cz, cz - z1), 0)))
    kmax = max(max(cx - x0, x1 - cx), max(max(cy - y0, y1 - cy), max(cz - z0, z1 - cz)))
    best = -1
    bd2 = _BIG
    for k in range(k0, kmax + 1):
        for bz in range(max(cz - k, z0), min(cz + k, z1) + 1):
            for by in range(max(cy - k, y0), min(cy + k, y1) + 1):
                row = nbx * (by + nby * bz)
                if abs(bz - cz) == k or abs(by - cy) == k:
                    for bx in range(max(cx - k, x0), min(cx + k, x1) + 1):
                        best, bd2 = _scan_bucket(pos, bhead, bnext, bx + row, qx, qy, qz, best, bd2)
                else:  # the ring's surface in this row: its two ends
                    if x0 <= cx - k <= x1:
                        best, bd2 = _scan_bucket(pos, bhead, bnext, cx - k + row, qx, qy, qz, best, bd2)
                    if k > 0 and x0 <= cx + k <= x1:
                        best, bd2 = _scan_bucket(pos, bhead, bnext, cx + k + row, qx, qy, qz, best, bd2)
        # every node not read yet lies outside the cube of rings 0..k, on a side where the
        # occupied box goes on: stop once the best is no farther than the nearest such face
        # (at least k bucket edges away; a face at the box's edge has no node beyond it)
        if best >= 0:
            out = _BIG
            if cx - k > x0:
                out = min(out, qx - (cx - k) * bs)
            if cx + k < x1:
                out = min(out, (cx + k + 1) * bs - qx)
            if cy - k > y0:
                out = min(out, qy - (cy - k) * bs)
            if cy + k < y1:
                out = min(out, (cy + k + 1) * bs - qy)
            if cz - k > z0:
                out = min(out, qz - (cz - k) * bs)
            if cz + k < z1:
                out = min(out, (cz + k + 1) * bs - qz)
            out = max(out, k * bs)
            if bd2 <= out * out:
                break
    return best, math.sqrt(bd2)


@njit
def _pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, ax, ay, az, bx, by, bz):
    """Whether edge ``a -> b`` (cell units) obeys the motion model's pitch rule (eq. 13).

    Without a lattice model (``lat`` False) every edge does. Otherwise the climb is
    within ``tan_max`` (the tangent of the pitch limit), and a pure vertical edge is
    legal only in the take-off column (centre ``(scx, scy)``, up to centre height
    ``top_c``) or the goal's column ``(gx, gy)``, unless ``vert_any``.
    """
    if not lat:
        return True
    ex = bx - ax
    ey = by - ay
    h = math.sqrt(ex * ex + ey * ey)
    dz = abs(bz - az)
    if h < 1e-9:
        if dz < 1e-9 or vert_any:
            return True
        if abs(ax - gx) < 1e-9 and abs(ay - gy) < 1e-9:
            return True
        return abs(ax - scx) < 1e-9 and abs(ay - scy) < 1e-9 and max(az, bz) <= top_c + 1e-9
    return dz <= h * tan_max + 1e-9


@njit
def _informed_sample(rng, best, cmin, cx, cy, cz, rot, sx, sy, sz, gx, gy, gz, nx, ny, zlo, zhi):
    """A uniform sample of the informed set (Gammell et al. 2014) inside the sampling box.

    The informed set of a path-length problem with best cost ``best`` is the prolate
    hyperspheroid with foci at the start ``s`` and goal ``g`` (centre ``c``), transverse
    diameter ``best`` and conjugate diameters ``sqrt(best^2 - cmin^2)``, ``cmin = |g - s|``;
    ``rot``'s first column is ``(g - s) / cmin``. Only points inside it can improve the
    solution. It is intersected with the box ``[0, nx) x [0, ny) x [zlo, zhi)`` by
    rejection: from the ellipsoid when it is the smaller of the two, else from the box
    (their paper's rule for the cheaper of the two). After 64 rejections (an ellipsoid
    mostly outside the box) a uniform point of the segment ``s -> g`` is used: it lies in
    the informed set (``|x - s| + |x - g| = cmin <= best``) and, when both foci are in the
    box, in the box (convex); otherwise that point clipped into the box.
    """
    r1 = 0.5 * best
    r2 = 0.5 * math.sqrt(max(best * best - cmin * cmin, 0.0))
    ve = 4.0 / 3.0 * math.pi * r1 * r2 * r2
    vb = nx * ny * (zhi - zlo)
    x = cx
    y = cy
    z = cz
    for _attempt in range(64):
        if ve < vb:
            while True:  # uniform in the unit ball (rejection from the cube)
                bx = 2.0 * _rand(rng) - 1.0
                by = 2.0 * _rand(rng) - 1.0
                bz = 2.0 * _rand(rng) - 1.0
                if bx * bx + by * by + bz * bz <= 1.0:
                    break
            lx = r1 * bx
            ly = r2 * by
            lz = r2 * bz
            x = cx + rot[0, 0] * lx + rot[0, 1] * ly + rot[0, 2] * lz
            y = cy + rot[1, 0] * lx + rot[1, 1] * ly + rot[1, 2] * lz
            z = cz + rot[2, 0] * lx + rot[2, 1] * ly + rot[2, 2] * lz
            if 0.0 <= x < nx and 0.0 <= y < ny and zlo <= z < zhi:
                return x, y, z
        else:
            x = _rand(rng) * nx
            y = _rand(rng) * ny
            z = zlo + _rand(rng) * (zhi - zlo)
            d1 = math.sqrt((x - sx) ** 2 + (y - sy) ** 2 + (z - sz) ** 2)
            d2 = math.sqrt((x - gx) ** 2 + (y - gy) ** 2 + (z - gz) ** 2)
            if d1 + d2 <= best:
                return x, y, z
    u = _rand(rng)
    x = sx + u * (gx - sx)
    y = sy + u * (gy - sy)
    z = sz + u * (gz - sz)
    return min(max(x, 0.0), nx - 1e-9), min(max(y, 0.0), ny - 1e-9), min(max(z, zlo), zhi - 1e-9)


@njit
def _set_heading(head, k, par, ax, ay, bx, by):
    """Node ``k`` reached from ``par`` along ``a -> b``: its heading is the edge's
    horizontal direction, or its parent's when the edge is vertical (eq. 14 skips
    vertical segments, :func:`uavfire.validity.turns_deg`)."""
    ex = bx - ax
    ey = by - ay
    h = math.sqrt(ex * ex + ey * ey)
    if h < 1e-9:
        head[k, 0] = head[par, 0]
        head[k, 1] = head[par, 1]
    else:
        head[k, 0] = ex / h
        head[k, 1] = ey / h


@njit
def _subtree_turns_ok(j, hx, hy, pos, child, sib_next, dgoal, gx, gy, cos_yaw, stack):
    """Whether node ``j``'s children (and goal link) keep the yaw limit if ``j``'s heading becomes ``(hx, hy)``.

    A child reached by a vertical edge inherits the heading, so its own children are
    checked too (down every chain of vertical edges).
    """
    top = 0
    stack[top] = j
    top += 1
    while top > 0:
        top -= 1
        u = stack[top]
        if dgoal[u] < _BIG and not turn_ok(hx, hy, gx - pos[u, 0], gy - pos[u, 1], cos_yaw):
            return False
        w = child[u]
        while w >= 0:
            ex = pos[w, 0] - pos[u, 0]
            ey = pos[w, 1] - pos[u, 1]
            if ex * ex + ey * ey < 1e-18:
                stack[top] = w  # vertical: w flies on with the same heading
                top += 1
            elif not turn_ok(hx, hy, ex, ey, cos_yaw):
                return False
            w = sib_next[w]
    return True


@njit
def _steer_add(occ, px, py, nx, ny, nz, eta, pos, parent, head, bhead, bnext, bbox, nn, t, nbx, nby, nbz, bs,
               ni, qx, qy, qz, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, cos_yaw, blk):
    """One RRT steering step of tree ``t`` from its node ``ni`` toward ``q``; the new node, or -1.

    The same edge rules as :func:`_rrt_chunk`'s steering: at most ``eta`` toward ``q``; on
    a lattice model snapped to a voxel centre with the climb clamped to the pitch limit
    (:func:`_pitch_ok`); the turn at ``ni`` from its heading within the yaw limit; the
    closed-box segment test. ``nn[t]`` counts tree ``t``'s nodes.
    """
    if nn[t] >= pos.shape[1]:
        return -1
    ax = pos[t, ni, 0]
    ay = pos[t, ni, 1]
    az = pos[t, ni, 2]
    ex = qx - ax
    ey = qy - ay
    ez = qz - az
    nd = math.sqrt(ex * ex + ey * ey + ez * ez)
    if nd < 1e-9:
        return -1
    sc = min(1.0, eta / nd)
    x = ax + ex * sc
    y = ay + ey * sc
    z = az + ez * sc
    if sc == 1.0:
        x, y, z = qx, qy, qz  # reach q exactly (the connect step's test for the junction)
    if lat:
        x = min(math.floor(x), nx - 1) + 0.5
        y = min(math.floor(y), ny - 1) + 0.5
        z = min(math.floor(z), nz - 1) + 0.5
        if not _pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, ax, ay, az, x, y, z):
            h = math.sqrt((x - ax) ** 2 + (y - ay) ** 2)
            dzmax = math.floor(h * tan_max + 1e-9)
            z = az + (dzmax if z > az else -dzmax)
        if abs(x - ax) + abs(y - ay) + abs(z - az) < 1e-9:
            return -1
    if not turn_ok(head[t, ni, 0], head[t, ni, 1], x - ax, y - ay, cos_yaw):
        return -1
    if not _segment_free(occ, px, py, ax, ay, az, x, y, z, blk):
        return -1
    k = nn[t]
    nn[t] += 1
    pos[t, k, 0] = x
    pos[t, k, 1] = y
    pos[t, k, 2] = z
    parent[t, k] = ni
    _set_heading(head[t], k, ni, ax, ay, x, y)
    _hash_insert(bhead[t], bnext[t], bbox[t], nbx, nby, nbz, bs, k, x, y, z)
    return k


@njit
def _connect_chunk(occ, px, py, nx, ny, nz, eta, rng, pos, parent, head, bhead, bnext, bbox, nn, nbx, nby, nbz, bs,
                   join, it0, it1, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, gz, zlo, zhi, cos_yaw, blk,
                   bound, sx, sy, sz, c_focal, cx, cy, cz, rot):
    """RRT-Connect (Kuffner & LaValle 2000) iterations ``it0 .. it1 - 1``: the first solution.

    Tree 0 grows from the start, tree 1 from the goal; in iteration ``it`` tree
    ``a = it % 2`` extends one step toward a uniform sample of the sampling box
    (:func:`_steer_add`), then the other tree steps greedily toward the new node until it
    reaches it exactly or is blocked. Every edge of either tree obeys the same rules as an
    RRT* edge (swept voxels, pitch or an exempt vertical, yaw), and they are symmetric:
    tree 1 stores, as heading, the direction of the edge from its parent (the reverse of
    the flight direction), and a turn's angle is the same flown either way. Where the
    trees meet, the turn from tree 0's heading into the reverse of tree 1's must keep the
    yaw limit too, so the joined path is legal at every node.

    Samples are uniform over the informed set of cost ``bound`` (cells,
    :func:`_informed_sample`): only there can a path of cost at most ``bound`` run, so
    the trees meet on such a path first if one exists; ``bound = inf`` samples the whole
    box. The caller raises the bound between chunks (:meth:`RRTStar.first_solution`).

    ``join = [node of tree 0, node of tree 1]`` at the meeting point (both -1 until then).
    Returns the iterations done (fewer than ``it1 - it0`` once the trees met, or when a
    tree's arrays are full).
    """
    for it in range(it0, it1):
        a = it & 1
        b = 1 - a
        if bound < _BIG:
            qx, qy, qz = _informed_sample(rng, bound, c_focal, cx, cy, cz, rot, sx, sy, sz, gx, gy, gz, nx, ny, zlo,
                                          zhi)
        else:
            qx = _rand(rng) * nx
            qy = _rand(rng) * ny
            qz = zlo + _rand(rng) * (zhi - zlo)
        ni, _d = _nearest(pos[a], bhead[a], bnext[a], nbx, nby, nbz, bs, qx, qy, qz, bbox[a])
        k = _steer_add(occ, px, py, nx, ny, nz, eta, pos, parent, head, bhead, bnext, bbox, nn, a, nbx, nby, nbz, bs,
                       ni, qx, qy, qz, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, cos_yaw, blk)
        if k < 0:
            if nn[a] >= pos.shape[1]:
                return it + 1
            continue
        tx = pos[a, k, 0]
        ty = pos[a, k, 1]
        tz = pos[a, k, 2]
        j, _d = _nearest(pos[b], bhead[b], bnext[b], nbx, nby, nbz, bs, tx, ty, tz, bbox[b])
        while True:
            m = _steer_add(occ, px, py, nx, ny, nz, eta, pos, parent, head, bhead, bnext, bbox, nn, b, nbx, nby, nbz,
                           bs, j, tx, ty, tz, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, cos_yaw, blk)
            if m < 0:
                break
            if abs(pos[b, m, 0] - tx) + abs(pos[b, m, 1] - ty) + abs(pos[b, m, 2] - tz) < 1e-9:
                n0 = k if a == 0 else m
                n1 = m if a == 0 else k
                if turn_ok(head[0, n0, 0], head[0, n0, 1], -head[1, n1, 0], -head[1, n1, 1], cos_yaw):
                    join[0] = n0
                    join[1] = n1
                    return it + 1
                break
            j = m
    return it1


@njit
def _near_set(pos, bhead, bnext, nbx, nby, nbz, bs, x, y, z, r, ni, near_idx, near_d, near_ok):
    """The nodes within ``r`` of ``(x, y, z)``, except ``ni``: ``(count, dup)``.

    Fills ``near_idx`` and ``near_d`` (their distances) and clears ``near_ok``, in the
    order of the buckets (z, y, x) and of each bucket's list; a bucket whose box lies
    farther than ``r`` is not read. ``dup``: a node sits at the point itself.
    """
    r2 = r * r
    cnt = 0
    dup = False
    for bz in range(max(np.int64((z - r) / bs), 0), min(np.int64((z + r) / bs), nbz - 1) + 1):
        ez = max(0.0, max(bz * bs - z, z - (bz + 1) * bs))
        dz2 = ez * ez
        if dz2 > r2:
            continue
        for by in range(max(np.int64((y - r) / bs), 0), min(np.int64((y + r) / bs), nby - 1) + 1):
            ey = max(0.0, max(by * bs - y, y - (by + 1) * bs))
            dyz2 = dz2 + ey * ey
            if dyz2 > r2:
                continue
            row = nbx * (by + nby * bz)
            for bx in range(max(np.int64((x - r) / bs), 0), min(np.int64((x + r) / bs), nbx - 1) + 1):
                ex = max(0.0, max(bx * bs - x, x - (bx + 1) * bs))
                if dyz2 + ex * ex > r2:
                    continue
                j = bhead[bx + row]
                while j >= 0:
                    ex = pos[j, 0] - x
                    ey = pos[j, 1] - y
                    ez = pos[j, 2] - z
                    d2 = ex * ex + ey * ey + ez * ez
                    if d2 < 1e-12:
                        dup = True  # a node already sits here (snapped points)
                    if d2 <= r2 and j != ni:
                        near_idx[cnt] = j
                        near_d[cnt] = math.sqrt(d2)
                        near_ok[cnt] = 0
                        cnt += 1
                    j = bnext[j]
    return cnt, dup


@njit
def _parent_edge_ok(occ, px, py, pos, j, x, y, z, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, blk):
    """Whether the edge from node ``j`` to ``(x, y, z)`` obeys the pitch rule and is free."""
    return (_pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, pos[j, 0], pos[j, 1], pos[j, 2], x, y, z)
            and _segment_free(occ, px, py, pos[j, 0], pos[j, 1], pos[j, 2], x, y, z, blk))


@njit
def _choose_parent(occ, px, py, pos, cost, head, ni, c_ni, near_idx, near_d, near_ok, near_c, near_t, cnt, x, y, z,
                   lat, tan_max, vert_any, scx, scy, top_c, gx, gy, cos_yaw, blk):
    """The new node's parent: ``(par, cost through it)``, ``(-1, inf)`` when no edge is legal.

    The rule is the sequential one: start from the nearest node ``ni`` (cost ``c_ni``, its
    edge already checked) if its turn keeps the yaw limit, then walk the near set in its
    order and take a node whose cost is lower by more than 1e-12 and whose edge is legal
    (turn, pitch, swept voxels). That walk checks the edge of every candidate cheaper
    than the best so far, in whatever order the hash lists them (about 11 checks a new
    node on the dual city). Here the candidates are tried cheapest first until one is
    legal: that is the walk's answer unless another candidate lies within 1e-12 of its
    cost (the walk would then keep whichever came first), and only then (or after 8
    candidates dropped, as each try reads the whole near set) is the walk itself run, on
    the checks already made. Same parent, 2-3 edge checks. ``near_ok[q]``
    records checked edges (1 free, 2 not) for the rewiring; ``near_c`` and ``near_t``
    are scratch.
    """
    par = -1
    cmin = np.inf
    ni_ok = turn_ok(head[ni, 0], head[ni, 1], x - pos[ni, 0], y - pos[ni, 1], cos_yaw)
    if ni_ok:
        par = ni
        cmin = c_ni
    for q in range(cnt):
        near_c[q] = cost[near_idx[q]] + near_d[q]
        near_t[q] = 0
    pq = -1
    walk = False
    tries = 0
    while True:  # the cheapest untried candidate below the best: legal, or tried and dropped
        qb = -1
        cb = cmin
        for q in range(cnt):
            if near_t[q] == 0 and near_c[q] < cb:
                cb = near_c[q]
                qb = q
        if qb < 0:
            break
        tries += 1
        if tries > 8:  # each try reads the whole near set: past a few, the walk is cheaper
            walk = True
            break
        near_t[qb] = 1
        j = near_idx[qb]
        if turn_ok(head[j, 0], head[j, 1], x - pos[j, 0], y - pos[j, 1], cos_yaw):
            free = _parent_edge_ok(occ, px, py, pos, j, x, y, z, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, blk)
            near_ok[qb] = 1 if free else 2
            if free:
                par = j
                cmin = cb
                pq = qb
                break
    if not walk:
        if par < 0:
            return par, cmin
        tie = pq >= 0 and ni_ok and not (cmin < c_ni - 1e-12)
        for q in range(cnt):
            if tie:
                break
            tie = q != pq and not (cmin < near_c[q] - 1e-12)
        if not tie:
            return par, cmin
    # a near tie (or many candidates dropped): the sequential walk decides
    par = -1
    cmin = np.inf
    if ni_ok:
        par = ni
        cmin = c_ni
    for q in range(cnt):
        j = near_idx[q]
        c = near_c[q]
        if c < cmin - 1e-12 and turn_ok(head[j, 0], head[j, 1], x - pos[j, 0], y - pos[j, 1], cos_yaw):
            if near_ok[q] == 0:
                ok = _parent_edge_ok(occ, px, py, pos, j, x, y, z, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, blk)
                near_ok[q] = 1 if ok else 2
            if near_ok[q] == 1:
                cmin = c
                par = j
    return par, cmin


@njit
def _rrt_chunk(occ, px, py, nx, ny, nz, gx, gy, gz, eta, gamma, goal_bias, rng,
               pos, parent, cost, child, sib_next, sib_prev, dgoal, head, bhead, bnext, bbox, nbx, nby, nbz, bs,
               meta, best_cost, trace, it0, it1, near_idx, near_d, near_ok, near_c, near_t, stack, stack2, blk,
               lat, tan_max, vert_any, scx, scy, top_c, zlo, zhi, cos_yaw,
               informed, sx, sy, sz, c_focal, cx, cy, cz, rot, conv_k, conv_rtol):
    """Run RRT* iterations ``it0 .. it1 - 1`` on the tree held in the arrays.

    ``bs >= eta`` is the bucket edge (cells), so a near query (radius <= eta) reads at
    most 2 buckets per axis.

    With a lattice motion model (``lat``): a steered point is snapped to its voxel's
    centre and its climb clamped to the pitch limit, and every edge (steering, choice
    of parent, goal link, rewiring) must pass :func:`_pitch_ok` as well as the
    swept-voxel test; samples are drawn with ``z`` in ``[zlo, zhi)`` (cells).

    Yaw (eq. 14): ``head[k]`` is node ``k``'s horizontal heading (unit; ``(0, 0)``
    before the first non-vertical edge). An edge ``a -> b`` is used only if the turn at
    ``a`` from ``head[a]`` is within the limit (:func:`uavfire.validity.turn_ok`,
    ``cos_yaw`` its cosine; -2 for no limit). Rewiring ``j`` under ``k`` changes
    ``j``'s heading, so it is done only if the turns at ``k`` and at ``j`` (toward
    ``j``'s children and goal link) stay within the limit: every root-goal path of the
    tree keeps the yaw limit at every node.

    Sampling: with probability ``goal_bias`` the goal; otherwise uniform over the box
    ``[0, nx) x [0, ny) x [zlo, zhi)`` (the altitude band), and once a solution exists
    and ``informed`` is set, uniform over its informed set (:func:`_informed_sample`).

    Early stop: once a solution exists, the run stops after the first iteration at which
    the best cost fell by at most ``conv_rtol`` (relative) over the last ``conv_k``
    iterations (``conv_k = 0``: never).

    ``meta = [n_nodes, best_node, first_solution_iteration, converged]``; ``best_cost[0]``
    is the best start-goal cost (cells; inf before a solution) and ``trace[it]`` its value
    after iteration ``it``. Returns the iterations done (``it1``, or fewer on an early stop).
    """
    n_nodes = meta[0]
    best_node = meta[1]
    sol_it = meta[2]
    best = best_cost[0]
    done = it1
    for it in range(it0, it1):
        if sol_it < 0 and best < _BIG:
            sol_it = it - 1  # found in the previous iteration (or before the tree grew)
        elif sol_it >= 0 and conv_k > 0 and it - 1 - conv_k >= sol_it and \
                trace[it - 1 - conv_k] - best <= conv_rtol * best:
            meta[3] = 1
            done = it
            break
        if _rand(rng) < goal_bias:
            qx, qy, qz = gx, gy, gz
        elif informed and best < _BIG:
            qx, qy, qz = _informed_sample(rng, best, c_focal, cx, cy, cz, rot, sx, sy, sz, gx, gy, gz, nx, ny, zlo,
                                          zhi)
        else:
            qx = _rand(rng) * nx
            qy = _rand(rng) * ny
            qz = zlo + _rand(rng) * (zhi - zlo)
        ni, nd = _nearest(pos, bhead, bnext, nbx, nby, nbz, bs, qx, qy, qz, bbox)
        if nd < 1e-9:
            trace[it] = best
            continue
        sc = min(1.0, eta / nd)
        x = pos[ni, 0] + (qx - pos[ni, 0]) * sc
        y = pos[ni, 1] + (qy - pos[ni, 1]) * sc
        z = pos[ni, 2] + (qz - pos[ni, 2]) * sc
        if lat:
            # snap to the voxel centre; clamp the climb to the pitch limit (whole layers)
            x = min(math.floor(x), nx - 1) + 0.5
            y = min(math.floor(y), ny - 1) + 0.5
            z = min(math.floor(z), nz - 1) + 0.5
            ex = x - pos[ni, 0]
            ey = y - pos[ni, 1]
            ez = z - pos[ni, 2]
            h = math.sqrt(ex * ex + ey * ey)
            if not _pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, pos[ni, 0], pos[ni, 1], pos[ni, 2], x, y, z):
                dzmax = math.floor(h * tan_max + 1e-9)
                z = pos[ni, 2] + (dzmax if ez > 0 else -dzmax)
            ez = z - pos[ni, 2]
            nd = math.sqrt(ex * ex + ey * ey + ez * ez)
            if nd < 1e-9:
                trace[it] = best
                continue
            sc = 1.0
        if not _segment_free(occ, px, py, pos[ni, 0], pos[ni, 1], pos[ni, 2], x, y, z, blk):
            trace[it] = best
            continue
        # near set within the Karaman-Frazzoli radius: the buckets the ball touches
        nn = n_nodes + 1
        r = min(gamma * (math.log(nn) / nn) ** (1.0 / 3.0), eta)
        cnt, dup = _near_set(pos, bhead, bnext, nbx, nby, nbz, bs, x, y, z, r, ni, near_idx, near_d, near_ok)
        if dup:
            trace[it] = best
            continue
        # choose the parent: the cheapest near node (or the nearest node) whose edge keeps the
        # yaw limit, the pitch rule and is free (:func:`_choose_parent`)
        par, cmin = _choose_parent(occ, px, py, pos, cost, head, ni, cost[ni] + nd * sc, near_idx, near_d, near_ok,
                                   near_c, near_t, cnt, x, y, z, lat, tan_max, vert_any, scx, scy, top_c, gx, gy,
                                   cos_yaw, blk)
        if par < 0:
            trace[it] = best
            continue
        k = n_nodes
        n_nodes += 1
        pos[k, 0] = x
        pos[k, 1] = y
        pos[k, 2] = z
        parent[k] = par
        cost[k] = cmin
        _set_heading(head, k, par, pos[par, 0], pos[par, 1], x, y)
        child[k] = -1
        sib_prev[k] = -1
        sib_next[k] = child[par]
        if child[par] >= 0:
            sib_prev[child[par]] = k
        child[par] = k
        dgoal[k] = _BIG
        _hash_insert(bhead, bnext, bbox, nbx, nby, nbz, bs, k, x, y, z)
        # goal link
        ex = gx - x
        ey = gy - y
        ez = gz - z
        dg = math.sqrt(ex * ex + ey * ey + ez * ez)
        if (dg <= eta and turn_ok(head[k, 0], head[k, 1], ex, ey, cos_yaw)
                and _pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, x, y, z, gx, gy, gz)
                and _segment_free(occ, px, py, x, y, z, gx, gy, gz, blk)):
            dgoal[k] = dg
            if cmin + dg < best:
                best = cmin + dg
                best_node = k
        elif lat and n_nodes < pos.shape[0]:
            # the goal's column (pure vertical flight is legal there): a goal above or
            # below the pitch cone is reached by climbing at the limit toward the column,
            # then vertically; the column point becomes a node of its own
            ex = gx - x
            ey = gy - y
            h = math.sqrt(ex * ex + ey * ey)
            if 1e-9 <= h <= eta:
                dzmax = math.floor(h * tan_max + 1e-9)
                zc = z + max(-dzmax, min(dzmax, gz - z))
                if (abs(zc - gz) > 1e-9 and turn_ok(head[k, 0], head[k, 1], ex, ey, cos_yaw)
                        and _segment_free(occ, px, py, x, y, z, gx, gy, zc, blk)
                        and _segment_free(occ, px, py, gx, gy, zc, gx, gy, gz, blk)):
                    c = n_nodes
                    n_nodes += 1
                    pos[c, 0] = gx
                    pos[c, 1] = gy
                    pos[c, 2] = zc
                    parent[c] = k
                    cost[c] = cmin + math.sqrt(h * h + (zc - z) * (zc - z))
                    head[c, 0] = ex / h
                    head[c, 1] = ey / h
                    child[c] = -1
                    sib_prev[c] = -1
                    sib_next[c] = child[k]
                    if child[k] >= 0:
                        sib_prev[child[k]] = c
                    child[k] = c
                    dgoal[c] = abs(gz - zc)
                    _hash_insert(bhead, bnext, bbox, nbx, nby, nbz, bs, c, gx, gy, zc)
                    if cost[c] + dgoal[c] < best:
                        best = cost[c] + dgoal[c]
                        best_node = c
        # rewire the near nodes through k
        for q in range(cnt):
            j = near_idx[q]
            if j == par:
                continue
            c = cmin + near_d[q]
            if c >= cost[j] - 1e-12:
                continue
            ex = pos[j, 0] - x
            ey = pos[j, 1] - y
            if not turn_ok(head[k, 0], head[k, 1], ex, ey, cos_yaw):
                continue
            h = math.sqrt(ex * ex + ey * ey)
            hjx = ex / h if h >= 1e-9 else head[k, 0]
            hjy = ey / h if h >= 1e-9 else head[k, 1]
            if cos_yaw > -1.5 and not _subtree_turns_ok(j, hjx, hjy, pos, child, sib_next, dgoal, gx, gy, cos_yaw,
                                                        stack2):
                continue
            if near_ok[q] == 0:
                free = (_pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, x, y, z, pos[j, 0], pos[j, 1], pos[j, 2])
                        and _segment_free(occ, px, py, x, y, z, pos[j, 0], pos[j, 1], pos[j, 2], blk))
                near_ok[q] = 1 if free else 2
            if near_ok[q] != 1:
                continue
            # unlink j from its old parent, link under k
            op = parent[j]
            if sib_prev[j] >= 0:
                sib_next[sib_prev[j]] = sib_next[j]
            else:
                child[op] = sib_next[j]
            if sib_next[j] >= 0:
                sib_prev[sib_next[j]] = sib_prev[j]
            parent[j] = k
            sib_prev[j] = -1
            sib_next[j] = child[k]
            if child[k] >= 0:
                sib_prev[child[k]] = j
            child[k] = j
            cost[j] = c
            head[j, 0] = hjx
            head[j, 1] = hjy
            # propagate the saving down j's subtree (costs recomputed, not shifted;
            # headings passed down vertical edges)
            top = 0
            stack[top] = j
            top += 1
            while top > 0:
                top -= 1
                u = stack[top]
                if dgoal[u] < _BIG and cost[u] + dgoal[u] < best:
                    best = cost[u] + dgoal[u]
                    best_node = u
                w = child[u]
                while w >= 0:
                    ex = pos[w, 0] - pos[u, 0]
                    ey = pos[w, 1] - pos[u, 1]
                    ez = pos[w, 2] - pos[u, 2]
                    cost[w] = cost[u] + math.sqrt(ex * ex + ey * ey + ez * ez)
                    if ex * ex + ey * ey < 1e-18:
                        head[w, 0] = head[u, 0]
                        head[w, 1] = head[u, 1]
                    stack[top] = w
                    top += 1
                    w = sib_next[w]
        trace[it] = best
    meta[0] = n_nodes
    meta[1] = best_node
    meta[2] = sol_it
    best_cost[0] = best
    return done


@njit
def _shortcut(occ, px, py, pts, lat, tan_max, vert_any, scx, scy, top_c, gx, gy, cos_yaw, blk):
    """Greedy shortcutting of a legal polyline (cell units) that keeps it legal.

    From each kept point ``i`` (heading ``H`` on arrival) jump to the farthest later
    point ``j`` whose straight segment is free (closed-box test) and within the pitch
    rule, whose turn at ``i`` from ``H`` keeps the yaw limit, and whose own heading
    keeps the yaw limit into the next original segment ``j -> j + 1``. ``j = i + 1``
    always qualifies (the input is legal and its turn at ``i + 1`` is checked when
    ``i`` was reached), so the output is legal: pitch, swept voxels and yaw.
    Returns the kept point indices.
    """
    n = pts.shape[0]
    keep = np.empty(n, np.int64)
    m = 0
    keep[m] = 0
    m += 1
    i = 0
    hx = 0.0
    hy = 0.0
    while i < n - 1:
        pick = i + 1
        phx = hx
        phy = hy
        for j in range(n - 1, i + 1, -1):
            ex = pts[j, 0] - pts[i, 0]
            ey = pts[j, 1] - pts[i, 1]
            if not turn_ok(hx, hy, ex, ey, cos_yaw):
                continue
            h = math.sqrt(ex * ex + ey * ey)
            nhx = ex / h if h >= 1e-9 else hx
            nhy = ey / h if h >= 1e-9 else hy
            # the next original non-vertical segment after j (verticals carry the heading on)
            q = j
            while q < n - 1 and (pts[q + 1, 0] - pts[q, 0]) ** 2 + (pts[q + 1, 1] - pts[q, 1]) ** 2 < 1e-18:
                q += 1
            if q < n - 1 and not turn_ok(nhx, nhy, pts[q + 1, 0] - pts[q, 0], pts[q + 1, 1] - pts[q, 1], cos_yaw):
                continue
            if not _pitch_ok(lat, tan_max, vert_any, scx, scy, top_c, gx, gy, pts[i, 0], pts[i, 1], pts[i, 2],
                             pts[j, 0], pts[j, 1], pts[j, 2]):
                continue
            if not _segment_free(occ, px, py, pts[i, 0], pts[i, 1], pts[i, 2], pts[j, 0], pts[j, 1], pts[j, 2],
                                 blk):
                continue
            pick = j
            phx = nhx
            phy = nhy
            break
        if pick == i + 1:
            ex = pts[i + 1, 0] - pts[i, 0]
            ey = pts[i + 1, 1] - pts[i, 1]
            h = math.sqrt(ex * ex + ey * ey)
            if h >= 1e-9:
                phx = ex / h
                phy = ey / h
        keep[m] = pick
        m += 1
        i = pick
        hx = phx
        hy = phy
    return keep[:m]


@njit
def _polyline_voxels(occ, px, py, pts, req, block_off):
    """Voxel chain (padded indices) of a polyline, staircases merged into diagonals.

    Returns the chain and a flag per step: 1 when the step is a legal unit move.
    """
    cap = 8
    for i in range(pts.shape[0] - 1):
        cap += np.int64(abs(pts[i + 1, 0] - pts[i, 0]) + abs(pts[i + 1, 1] - pts[i, 1])
                        + abs(pts[i + 1, 2] - pts[i, 2])) + 16
    raw = np.empty(cap, np.int64)
    n = 0
    for i in range(pts.shape[0] - 1):
        m0 = n
        _, n = _traverse(occ, px, py, pts[i, 0], pts[i, 1], pts[i, 2], pts[i + 1, 0], pts[i + 1, 1], pts[i + 1, 2], raw, n,
                         raw[:0])
        if m0 > 0 and raw[m0] == raw[m0 - 1]:  # the join voxel is shared
            raw[m0:n - 1] = raw[m0 + 1:n]
            n -= 1
    # greedy merge: from voxel i jump to the farthest of i+1..i+3 one legal move away
    out = np.empty(n, np.int64)
    ok = np.empty(n, np.uint8)
    m = 0
    i = 0
    out[0] = raw[0]
    while i < n - 1:
        u = raw[i]
        ux = u % px
        uy = (u // px) % py
        uz = u // (px * py)
        blocked = 0
        for b in range(27):
            if occ[u + block_off[b]] != 0:
                blocked |= 1 << b
        nxt = i + 1
        good = 0
        for j in range(min(i + 3, n - 1), i, -1):
            v = raw[j]
            ddx = v % px - ux
            ddy = (v // px) % py - uy
            ddz = v // (px * py) - uz
            if abs(ddx) > 1 or abs(ddy) > 1 or abs(ddz) > 1 or (ddx == 0 and ddy == 0 and ddz == 0):
                continue
            bits = 0
            for ex in range(min(0, ddx), max(0, ddx) + 1):
                for ey in range(min(0, ddy), max(0, ddy) + 1):
                    for ez in range(min(0, ddz), max(0, ddz) + 1):
                        if ex != 0 or ey != 0 or ez != 0:
                            bits |= 1 << ((ex + 1) + 3 * (ey + 1) + 9 * (ez + 1))
            if blocked & bits:
                continue
            nxt = j
            good = 1
            break
        ok[m] = good
        m += 1
        out[m] = raw[nxt]
        i = nxt
    return out[:m + 1], ok[:m]


@njit
def _held_keys(keys, heads, nxt, lo_s, hi_s, own, n_nodes, n_owners, min_dur_s, t0_s):
    """Padded voxel indices of a reservation table where a flight ends holding its last point.

    A flight's last point is reserved until its hold ends, the latest time of any of its
    intervals: a voxel qualifies when it holds an interval of some owner that ends at
    that owner's latest time, still open at ``t0_s`` and at least ``min_dur_s`` long (a
    UAV standing there, not one passing by: a transit interval ends when its segment does).
    """
    last = np.full(n_owners, -np.inf)
    for i in range(n_nodes):
        last[own[i]] = max(last[own[i]], hi_s[i])
    out = np.empty(keys.size, np.int64)
    m = 0
    for h in range(keys.size):
        if keys[h] < 0:
            continue
        node = heads[h]
        while node >= 0:
            o = own[node]
            if hi_s[node] > t0_s and hi_s[node] >= last[o] - 1e-9 and hi_s[node] - lo_s[node] >= min_dur_s:
                out[m] = keys[h]
                m += 1
                break
            node = nxt[node]
    return out[:m]


def held_voxels(problem: Problem, min_dur_s: float) -> np.ndarray:
    """Voxels RRT* treats as blocked: where other UAVs hold their stations (sorted padded indices).

    Each earlier flight's last point is reserved until its hold ends (``fleet.on_station_s``
    after arrival, and the return's exit): the intervals that end at their owner's latest
    time (:func:`_held_keys`), still open at launch and at least ``min_dur_s`` long. A
    flight through such a station would conflict for longer than a wait can cover, and
    resolution would make the leg ``infeasible``. The held voxels and their 26 neighbours are
    blocked (a segment touching none of them has no voxel of the conflict rule's cover
    among the held ones: a cover voxel's centre is within ``sqrt(3)/2`` cells of the
    segment, so it is a touched voxel or a neighbour of one,
    :mod:`uavfire.fleet.reservations`), except in the take-off column below the band,
    where waiting is resolution's job. Empty without reservations.
    """
    res = problem.reservations
    if res is None or not hasattr(res, "keys") or getattr(res, "grid", None) is None \
            or res.grid.shape != problem.grid.shape:
        return _NOCHAIN
    n_nodes = int(res.n_intervals)
    if n_nodes == 0:
        return _NOCHAIN
    n_owners = int(res.owner[:n_nodes].max()) + 1
    keys = _held_keys(res.keys, res.heads, res.nxt, res.lo_s, res.hi_s, res.owner, n_nodes, n_owners,
                      float(min_dur_s), float(problem.t0_s))
    if keys.size == 0:
        return _NOCHAIN
    pg = problem.grid.padded
    px, py = pg.px, pg.py
    d = np.array([dx + px * (dy + py * dz) for dz in (-1, 0, 1) for dy in (-1, 0, 1) for dx in (-1, 0, 1)],
                 np.int64)
    v = np.unique((keys[:, None] + d[None, :]).ravel())
    x, y, z = v % px - 1, (v // px) % py - 1, v // (px * py) - 1
    sx, sy, _sz = problem.start
    top = problem.grid.nz if problem.takeoff_top_z is None else int(problem.takeoff_top_z)
    shaft = (np.abs(x - sx) <= 1) & (np.abs(y - sy) <= 1) & (z <= top)
    v = np.ascontiguousarray(v[~shaft])
    ends = np.array([pg.index(problem.start), pg.index(problem.goal)], np.int64)
    if np.isin(ends, v).any():  # a held goal is resolution's to report, not a reason to find nothing
        return _NOCHAIN
    return v


# -- planner ----------------------------------------------------------------------


_GRID_FACTS: "weakref.WeakKeyDictionary[VoxelGrid, tuple]" = weakref.WeakKeyDictionary()


def grid_facts(grid: VoxelGrid) -> tuple[float, int]:
    """``(free voxels, highest layer with a free voxel)`` of a grid, cached per grid.

    The free volume sets the rewiring constant; the top free layer bounds the sampling
    box (above it, e.g. over the altitude band's ceiling, every sample would be wasted).
    Counted a layer at a time: a mask of the whole grid was a transient of one byte per
    voxel (96 MB on the large city), the peak of a large-city RRT* job.
    """
    f = _GRID_FACTS.get(grid)
    if f is None:
        per_layer = np.array([np.count_nonzero(layer == 0) for layer in grid.occ], np.int64)
        layers = np.flatnonzero(per_layer)
        f = (float(per_layer.sum()), int(layers[-1]) if layers.size else grid.nz - 1)
        _GRID_FACTS[grid] = f
    return f


def sampling_band(problem: Problem) -> tuple[float, float]:
    """``[zlo, zhi)`` (cells) of the sampling box: the altitude band of eq. 11.

    Below the take-off top (``Problem.takeoff_top_z``, the band's floor in a city) only
    the take-off shaft is free and the tree starts at its top; above the highest free
    layer (the band's ceiling) nothing is. Without a take-off top the box starts at 0.
    """
    top_free = grid_facts(problem.grid)[1]
    zlo = 0.0 if problem.takeoff_top_z is None else float(min(problem.takeoff_top_z, top_free))
    return zlo, float(top_free + 1)


def informed_frame(s, g) -> tuple[float, np.ndarray]:
    """``(cmin, rot)``: the focal distance and a rotation whose first column is ``(g - s) / cmin``."""
    d = np.asarray(g, np.float64) - np.asarray(s, np.float64)
    cmin = float(np.linalg.norm(d))
    if cmin < 1e-12:
        return 0.0, np.eye(3)
    a1 = d / cmin
    helper = np.array([1.0, 0.0, 0.0]) if abs(a1[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a2 = np.cross(a1, helper)
    a2 /= np.linalg.norm(a2)
    a3 = np.cross(a1, a2)
    return cmin, np.ascontiguousarray(np.column_stack([a1, a2, a3]))


def kf_gamma(free_cells: float, gamma_factor: float, dim: int = 3) -> float:
    """Karaman & Frazzoli's rewiring constant ``gamma_factor * gamma*`` (cell units).

    ``gamma* = 2 (1 + 1/d)^(1/d) (mu(X_free) / zeta_d)^(1/d)``, ``zeta_3 = 4 pi / 3``.
    """
    zeta = 4.0 / 3.0 * math.pi
    return gamma_factor * 2.0 * (1.0 + 1.0 / dim) ** (1.0 / dim) * (free_cells / zeta) ** (1.0 / dim)


def problem_seed(seed: int, start, goal) -> int:
    """A 64-bit RNG state from the config seed and the problem's start and goal."""
    h = (int(seed) * 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    for c in (*start, *goal):
        h = ((h ^ (int(c) + 0x7F4A7C15)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    return h


#: the fewest iterations a kernel call runs when the budget is nearly spent (a call's own cost is ~0.1 ms)
MIN_CHUNK = 64


def chunk_end(it: int, chunk: int, max_iterations: int, elapsed_s: float, budget_s: float) -> int:
    """The iteration at which the next kernel call stops: ``chunk`` iterations on, fewer near the budget.

    The clock is read between kernel calls only. A fixed chunk of 2048 iterations (about 30 ms
    on the city grids) overran the 0.2 s budget by about half a chunk per leg (the paper sweep's
    RRT* legs took a median 0.215 s). Past the first chunk, the rest of the budget at the rate
    measured so far (``it / elapsed_s``) bounds the call, at least :data:`MIN_CHUNK` iterations.
    Iterations get dearer as the tree grows (more near nodes), so the rate so far overestimates
    the next call's and the call may still end a little past the budget; the next clock read
    then stops the search. In the first-solution search a cut chunk also raises its cost bound
    one level sooner, which only matters in the last chunk before the budget. An iteration cap
    ``max_iterations`` always holds exactly.
    """
    end = it + chunk
    if it > 0 and elapsed_s > 0.0 and math.isfinite(budget_s):
        left = (budget_s - elapsed_s) * (it / elapsed_s)  # may be huge (a tiny elapsed) or negative
        if left < chunk:
            end = it + min(chunk, max(MIN_CHUNK, int(left) + 1 if left > 0.0 else 0))
    return min(end, max_iterations)


class RRTStar:
    """RRT* planner (continuous, anytime; cost = path length, eq. 6).

    Parameters
    ----------
    cfg : RRTStarConfig, optional
        Budgets, step, goal bias, gamma factor and seed; keyword arguments build one.
    """

    name = "rrt_star"
    #: iterations per kernel call between wall-clock checks
    chunk = 2048
    #: bucket-count target of the spatial hash on large grids
    max_buckets = 32768
    #: the RRT* tree's bucket edge is eta / fine_div, coarser only to keep at most ~max_fine_buckets buckets
    fine_div = 3.0
    max_fine_buckets = 1 << 21
    #: RRT-Connect iterations per cost bound of the first-solution search, and bounds tried before the whole box
    bound_chunk = 1024
    bound_levels = 8
    #: a final hold shorter than this (s) is not treated as an obstacle (:func:`held_voxels`)
    hold_min_s = 60.0

    def __init__(self, cfg: RRTStarConfig | None = None, **kw):
        self.cfg = config_or_kwargs(RRTStarConfig, cfg, kw)
        self._bhead = None  # the RRT* tree's bucket heads, all -1 between queries
        self._arrays: dict = {}  # the trees' arrays (:meth:`_scratch`)

    def _scratch(self, name: str, shape, dtype) -> np.ndarray:
        """The planner's array ``name`` (uninitialised; a new one when the shape changes)."""
        a = self._arrays.get(name)
        shape = (shape,) if isinstance(shape, int) else tuple(shape)
        if a is None or a.shape != shape or a.dtype != np.dtype(dtype):
            a = self._arrays[name] = np.empty(shape, dtype)
        return a

    @classmethod
    def from_config(cls, cfg: RRTStarConfig) -> "RRTStar":
        return cls(cfg)

    @staticmethod
    def rules(problem: Problem) -> tuple:
        """The motion model's edge rules as kernel scalars:
        ``(lat, tan_max, vert_any, scx, scy, top_c, cos_yaw)`` (:func:`_rrt_chunk`)."""
        ms = problem.motion
        lat = is_lattice(problem)
        nz = problem.grid.shape[0]
        tan_max = math.tan(math.radians(ms.max_pitch_deg)) if lat else 0.0
        vert_any = bool(ms.vertical_anywhere) if lat else True
        top_c = (nz - 1 if problem.takeoff_top_z is None else int(problem.takeoff_top_z)) + 0.5
        cos_yaw = yaw_cos(problem.uav.max_yaw_deg) if lat else -2.0
        return lat, tan_max, vert_any, problem.start[0] + 0.5, problem.start[1] + 0.5, top_c, cos_yaw

    def shortcut(self, problem: Problem, pts_cells: np.ndarray, blk: np.ndarray = _NOCHAIN) -> np.ndarray:
        """The node path with greedy legal shortcuts (:func:`_shortcut`): pitch, swept voxels and yaw kept."""
        lat, tan_max, vert_any, scx, scy, top_c, cos_yaw = self.rules(problem)
        pg = problem.grid.padded
        g = np.asarray(problem.goal, np.float64) + 0.5
        pts = np.ascontiguousarray(pts_cells, dtype=np.float64)
        keep = _shortcut(pg.occ, pg.px, pg.py, pts, lat, tan_max, vert_any, scx, scy, top_c, g[0], g[1], cos_yaw,
                         blk)
        return pts[keep]

    def grow(self, problem: Problem, t_start: float | None = None, blk: np.ndarray = _NOCHAIN):
        """Grow the tree; returns ``(iterations, trace_cells, trace_s, node_path_cells or None, stop)``.

        With ``connect`` (the default) the first solution comes from RRT-Connect
        (:meth:`first_solution`); its path, shortcut, seeds the RRT* tree, which then
        refines it with informed sampling (:func:`_rrt_chunk`). ``stop`` is ``"time"``
        (the clock ran out), ``"converged"`` (the early stop) or ``"iterations"`` (the
        cap); ``trace_s[i]`` is the time since ``t_start`` after iteration ``i``
        (interpolated linearly within each kernel chunk); both phases count iterations
        and share the one budget. ``blk``: further voxels to avoid (:func:`held_voxels`).
        """
        c = self.cfg
        t_start = time.perf_counter() if t_start is None else t_start
        grid = problem.grid
        pg = grid.padded
        nz, ny, nx = grid.shape
        eta = float(c.step_cells)
        free = grid_facts(grid)[0]
        gamma = kf_gamma(free, c.gamma_factor)
        lat, tan_max, vert_any, _scx, _scy, top_c, cos_yaw = self.rules(problem)
        zlo, zhi = sampling_band(problem)
        s = np.asarray(problem.start, np.float64) + 0.5
        gpt = np.asarray(problem.goal, np.float64) + 0.5
        # bucket edge: eta, but coarse enough that a grid has at most ~32k buckets, so a
        # nearest query on a huge grid does not scan millions of empty buckets
        bs = max(eta, (nx * ny * nz / self.max_buckets) ** (1.0 / 3.0))
        nbx, nby, nbz = (max(1, math.ceil(n / bs)) for n in (nx, ny, nz))
        hashing = (nbx, nby, nbz, bs)
        # the RRT* tree's buckets are finer (eta / fine_div): its informed samples fill a small
        # region densely, and a nearest query then reads a few nodes, not thousands
        fs = max(eta / self.fine_div, (nx * ny * nz / self.max_fine_buckets) ** (1.0 / 3.0))
        nfx, nfy, nfz = (max(1, math.ceil(n / fs)) for n in (nx, ny, nz))
        rng = np.array([problem_seed(c.seed, problem.start, problem.goal)], np.uint64)
        trace = np.full(min(c.max_iterations, self.chunk * 32), np.inf)  # grown as needed (_room)
        it = 0
        timed_out = False
        # (iterations done, elapsed s) at every chunk boundary: the trace's clock
        clock_it, clock_s = [0], [time.perf_counter() - t_start]
        chain = None
        if c.connect and problem.start != problem.goal:
            it, timed_out, chain = self.first_solution(problem, rng, hashing, clock_it, clock_s, t_start, blk)
            trace = _room(trace, it)
            if chain is None:
                trace_s = np.interp(np.arange(1, it + 1, dtype=np.float64), np.asarray(clock_it, np.float64),
                                    np.asarray(clock_s))
                return it, trace[:it], trace_s, None, "time" if timed_out else "iterations"
            chain = self.shortcut(problem, chain, blk)
        # the RRT* tree: per iteration a node and perhaps its goal-column point; the seed
        cap = 2 * c.max_iterations + 2 + (0 if chain is None else len(chain))
        room = 2 * c.max_iterations + 2 + max(4096, cap - 2 * c.max_iterations - 2)  # one size for most queries
        # the tree's arrays are the planner's, reused by every query (entries are written
        # before they are read): a job does not allocate and fault in ~300 MB of fresh
        # arrays per leg, which fragmented the heap until a 7-day large-city job passed 1 GB
        sb = self._scratch
        pos = sb("pos", (room, 3), np.float64)[:cap]
        parent = sb("parent", room, np.int64)[:cap]
        cost = sb("cost", room, np.float64)[:cap]
        child = sb("child", room, np.int64)[:cap]
        sib_next = sb("sib_next", room, np.int64)[:cap]
        sib_prev = sb("sib_prev", room, np.int64)[:cap]
        dgoal = sb("dgoal", room, np.float64)[:cap]
        head = sb("head", (room, 2), np.float64)[:cap]
        head[0] = 0.0  # the root has no heading
        bnext = sb("bnext", room, np.int64)[:cap]
        # the bucket heads are kept between queries (a large city has 1.6 M of them) and
        # cleared after use through the nodes' buckets
        bhead, self._bhead = self._bhead, None
        if bhead is None or bhead.size != nfx * nfy * nfz:
            bhead = np.full(nfx * nfy * nfz, -1, np.int64)
        bbox = empty_bbox()
        near_idx = sb("near_idx", room, np.int64)[:cap]
        near_d = sb("near_d", room, np.float64)[:cap]
        near_ok = sb("near_ok", room, np.uint8)[:cap]
        near_c = sb("near_c", room, np.float64)[:cap]
        near_t = sb("near_t", room, np.uint8)[:cap]
        stack = sb("stack", room, np.int64)[:cap]
        stack2 = sb("stack2", room, np.int64)[:cap]
        best = np.array([np.inf])
        meta = np.array([0, -1, -1, 0], np.int64)
        if chain is not None:
            # the first solution as a chain of tree nodes, the goal its last (goal link 0)
            seed_nodes = chain
        else:
            seed_nodes = [s]
            if lat and problem.start != problem.goal and top_c > s[2] and not vert_any:
                # the take-off shaft: climb the start's column first (below the band it is
                # the only free column), then grow from its top
                top_pt = np.array([s[0], s[1], min(top_c, nz - 0.5)])
                if top_pt[2] > s[2] and _segment_free(pg.occ, pg.px, pg.py, *s, *top_pt, blk):
                    seed_nodes.append(top_pt)
        for k, p in enumerate(seed_nodes):
            pos[k] = p
            parent[k] = k - 1
            child[k] = sib_next[k] = sib_prev[k] = -1
            dgoal[k] = np.inf
            if k:
                child[k - 1] = k
                cost[k] = cost[k - 1] + float(np.linalg.norm(pos[k] - pos[k - 1]))
                _set_heading(head, k, k - 1, pos[k - 1, 0], pos[k - 1, 1], pos[k, 0], pos[k, 1])
            else:
                cost[k] = 0.0
            _hash_insert(bhead, bnext, bbox, nfx, nfy, nfz, fs, k, *pos[k])
        meta[0] = len(seed_nodes)
        if chain is not None or problem.start == problem.goal:
            last = len(seed_nodes) - 1
            meta[1] = last
            dgoal[last] = 0.0
            best[0] = cost[last]
            if it:
                trace[it - 1] = best[0]  # found in the iteration the trees met
                meta[2] = it - 1
        cmin, rot = informed_frame(s, gpt)
        ctr = 0.5 * (s + gpt)
        # the budget is shared: a first solution found at its end leaves no refinement
        timed_out = timed_out or (it > 0 and time.perf_counter() - t_start >= c.time_budget_s)
        while it < c.max_iterations and not timed_out:
            end = chunk_end(it, self.chunk, c.max_iterations, time.perf_counter() - t_start, c.time_budget_s)
            trace = _room(trace, end)
            it = _rrt_chunk(pg.occ, pg.px, pg.py, nx, ny, nz, gpt[0], gpt[1], gpt[2], eta, gamma, float(c.goal_bias),
                            rng, pos, parent, cost, child, sib_next, sib_prev, dgoal, head, bhead, bnext, bbox,
                            nfx, nfy, nfz, fs, meta, best, trace, it, end, near_idx, near_d, near_ok, near_c, near_t, stack,
                            stack2,
                            blk, lat, tan_max, vert_any, float(s[0]), float(s[1]), top_c, zlo, zhi, cos_yaw,
                            bool(c.informed), float(s[0]), float(s[1]), float(s[2]), cmin,
                            float(ctr[0]), float(ctr[1]), float(ctr[2]), rot, int(c.converge_window),
                            float(c.converge_rtol))
            elapsed = time.perf_counter() - t_start
            clock_it.append(it)
            clock_s.append(elapsed)
            if meta[3]:  # converged: the early stop
                break
            if it < c.max_iterations and elapsed >= c.time_budget_s:
                timed_out = True
                break
        # elapsed time after each iteration, interpolated within the chunks
        trace_s = np.interp(np.arange(1, it + 1, dtype=np.float64), np.asarray(clock_it, np.float64),
                            np.asarray(clock_s))
        trace = trace[:it]
        _hash_clear(bhead, pos, int(meta[0]), nfx, nfy, nfz, fs)
        self._bhead = bhead
        stop = "time" if timed_out else ("converged" if meta[3] else "iterations")
        if meta[1] < 0:
            return it, trace, trace_s, None, stop
        nodes = []
        k = int(meta[1])
        while k >= 0:
            nodes.append(pos[k].copy())
            k = int(parent[k])
        nodes.reverse()
        if problem.start != problem.goal and not np.array_equal(nodes[-1], gpt):
            nodes.append(gpt)  # (a snapped node may sit on the goal itself)
        return it, trace, trace_s, np.array(nodes), stop

    def first_solution(self, problem: Problem, rng, hashing, clock_it: list, clock_s: list, t_start: float,
                       blk: np.ndarray = _NOCHAIN):
        """RRT-Connect from the start and the goal (:func:`_connect_chunk`) until the trees meet.

        Tree 0 starts with the take-off shaft (root and the top of the start's column),
        tree 1 with the goal's column (the goal and the free voxels straight above and
        below it inside the sampling band, where vertical flight is exempt from eq. 13),
        so neither has to find those columns by chance. Returns ``(iterations, timed_out,
        path_cells or None)``; the path runs start to goal, every segment a legal edge.
        """
        c = self.cfg
        nbx, nby, nbz, bs = hashing
        grid = problem.grid
        pg = grid.padded
        nz, ny, nx = grid.shape
        lat, tan_max, vert_any, scx, scy, top_c, cos_yaw = self.rules(problem)
        zlo, zhi = sampling_band(problem)
        s = np.asarray(problem.start, np.float64) + 0.5
        g = np.asarray(problem.goal, np.float64) + 0.5
        cap = c.max_iterations + 2 * nz + 2
        sb = self._scratch
        pos = sb("c_pos", (2, cap, 3), np.float64)
        parent = sb("c_parent", (2, cap), np.int64)
        head = sb("c_head", (2, cap, 2), np.float64)
        head[:, 0] = 0.0  # the roots have no heading
        bhead = np.full((2, nbx * nby * nbz), -1, np.int64)
        bnext = sb("c_bnext", (2, cap), np.int64)
        bbox = np.stack([empty_bbox(), empty_bbox()])
        nn = np.zeros(2, np.int64)

        def add(t, p, par):
            k = int(nn[t])
            pos[t, k] = p
            parent[t, k] = par
            if par >= 0:
                _set_heading(head[t], k, par, pos[t, par, 0], pos[t, par, 1], p[0], p[1])
            _hash_insert(bhead[t], bnext[t], bbox[t], nbx, nby, nbz, bs, k, *p)
            nn[t] += 1
            return k

        add(0, s, -1)
        add(1, g, -1)
        if lat and not vert_any:
            top = np.array([s[0], s[1], min(top_c, nz - 0.5)])
            if top[2] > s[2] and _segment_free(pg.occ, pg.px, pg.py, *s, *top, blk):
                add(0, top, 0)
            for step in (1.0, -1.0):  # the goal column, up and down, one layer per node
                par, p = 0, g.copy()
                while zlo + 0.5 <= p[2] + step < zhi:
                    q = p + np.array([0.0, 0.0, step])
                    if not _segment_free(pg.occ, pg.px, pg.py, *p, *q, blk):
                        break
                    par, p = add(1, q, par), q
        join = np.array([-1, -1], np.int64)
        cmin, rot = informed_frame(s, g)
        ctr = 0.5 * (s + g)
        it = 0
        level = 0
        timed_out = False
        while it < c.max_iterations:
            end = chunk_end(it, self.bound_chunk, c.max_iterations, time.perf_counter() - t_start, c.time_budget_s)
            # the cost bound of this chunk's samples: 1.25, 1.5, 2, 3, 5, 9, ... x the straight line
            bound = cmin * (1.0 + 0.25 * 2.0 ** level) if level < self.bound_levels and cmin > 0 else np.inf
            level += 1
            done = _connect_chunk(pg.occ, pg.px, pg.py, nx, ny, nz, float(c.step_cells), rng, pos, parent, head,
                                  bhead, bnext, bbox, nn, nbx, nby, nbz, bs, join, it, end, lat, tan_max, vert_any,
                                  scx, scy, top_c, float(g[0]), float(g[1]), float(g[2]), zlo, zhi, cos_yaw, blk,
                                  bound, float(s[0]), float(s[1]), float(s[2]), cmin, float(ctr[0]), float(ctr[1]),
                                  float(ctr[2]), rot)
            full = done < end and join[0] < 0
            it = done
            elapsed = time.perf_counter() - t_start
            clock_it.append(it)
            clock_s.append(elapsed)
            if join[0] >= 0 or full:
                break
            if it < c.max_iterations and elapsed >= c.time_budget_s:
                timed_out = True
                break
        if join[0] < 0:
            return it, timed_out, None
        out = []
        k = int(join[0])
        while k >= 0:
            out.append(pos[0, k].copy())
            k = int(parent[0, k])
        out.reverse()
        k = int(parent[1, join[1]])
        while k >= 0:
            out.append(pos[1, k].copy())
            k = int(parent[1, k])
        return it, timed_out, np.array(out)

    def voxel_path(self, grid: VoxelGrid, pts_cells: np.ndarray) -> np.ndarray:
        """Legal 26-move voxel path (unpadded, (n, 3)) along a collision-free polyline."""
        pg = grid.padded
        chain, ok = _polyline_voxels(pg.occ, pg.px, pg.py, np.ascontiguousarray(pts_cells), MOVE_REQUIRED,
                                     pg.block_offsets_u)
        vox = pg.unravel(chain)
        if ok.all():
            return vox
        # a join between segments that is not one legal move (an end point exactly on
        # a face): repair it with exact A* between the two voxels
        astar = AStar()
        out = [vox[0]]
        for i in range(len(ok)):
            if ok[i]:
                out.append(vox[i + 1])
                continue
            _code, _e, _c, pp = astar.search(grid, tuple(vox[i]), tuple(vox[i + 1]))
            out.extend(pg.unravel(pp)[1:])
        return np.array(out, np.int64)

    def plan(self, problem: Problem) -> PlanResult:
        t0 = time.perf_counter()
        err = problem.input_error()
        if err:
            return PlanResult(Status.INVALID_INPUT, message=err)
        # the components without an int32 label per voxel (400 MB on the large city), shared with APF
        if not sparse_components(problem.grid).connected(problem.start, problem.goal):
            return PlanResult(Status.UNREACHABLE, runtime_s=time.perf_counter() - t0,
                              message=f"goal {problem.goal} is not face-connected to start {problem.start}")
        # stations (and waits) of other UAVs are obstacles for this flight (held_voxels)
        blk = held_voxels(problem, self.hold_min_s)
        it, trace, trace_s, pts, stop = self.grow(problem, t0, blk)
        cell = problem.grid.cell_m
        trace_m = trace * cell
        if pts is None:
            why = f"time budget {self.cfg.time_budget_s} s" if stop == "time" else \
                f"iteration budget {self.cfg.max_iterations}"
            return PlanResult(Status.TIMEOUT, iterations=it, converge_iter=it, trace=trace_m, trace_s=trace_s,
                              runtime_s=time.perf_counter() - t0, message=f"no path to the goal within the {why}")
        if is_lattice(problem):
            # nodes sit at voxel centres and every edge is a legal straight segment of
            # the motion model whose turns keep the yaw limit: the path is the node
            # voxels, shortened by legal shortcuts
            pts = self.shortcut(problem, pts, blk)
            path = np.floor(pts).astype(np.int64)
        else:
            path = self.voxel_path(problem.grid, pts)
        runtime = time.perf_counter() - t0
        return finish_path(problem, path, iterations=it, converge_iter=converge_iteration(trace_m), trace=trace_m,
                           trace_s=trace_s, runtime_s=runtime,
                           message=f"tree cost {trace_m[-1] if it else 0.0:.6g} m after {it} iterations "
                                   f"(stopped by {stop}); {len(pts) - 1} segments")
