"""Slow, obvious reference implementations for the foundation's kernels.

Nothing here imports a kernel or ``uavfire.grid``'s move tables: the move rule
and the step lengths are written out again from DESIGN.md ("Grid") so that a
bug in the package cannot hide in its own reference.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra


def legal_moves(occ, v):
    """Yield ``(target, length_cells)`` of every legal 26-move from free voxel ``v``.

    Legal: the target lies in the grid and every voxel of the box between source
    and target (other than the source) is free.
    """
    nz, ny, nx = occ.shape
    x, y, z = v
    for dx, dy, dz in itertools.product((-1, 0, 1), repeat=3):
        if (dx, dy, dz) == (0, 0, 0):
            continue
        ok = True
        for ex in sorted({0, dx}):
            for ey in sorted({0, dy}):
                for ez in sorted({0, dz}):
                    cx, cy, cz = x + ex, y + ey, z + ez
                    if not (0 <= cx < nx and 0 <= cy < ny and 0 <= cz < nz) or occ[cz, cy, cx] != 0:
                        ok = False
        if ok:
            yield (x + dx, y + dy, z + dz), math.sqrt(dx * dx + dy * dy + dz * dz)


def dijkstra_python(occ, start, goal):
    """Shortest path length in cells by plain Dijkstra with heapq; inf if unreachable."""
    dist = {tuple(start): 0.0}
    heap = [(0.0, tuple(start))]
    done = set()
    while heap:
        d, v = heapq.heappop(heap)
        if v in done:
            continue
        done.add(v)
        if v == tuple(goal):
            return d
        for w, c in legal_moves(occ, v):
            nd = d + c
            if nd < dist.get(w, math.inf):
                dist[w] = nd
                heapq.heappush(heap, (nd, w))
    return math.inf


def dijkstra_scipy(occ, start, goal):
    """The same length by scipy's csgraph Dijkstra (an independent oracle; small grids)."""
    nz, ny, nx = occ.shape
    idx = lambda v: v[0] + nx * (v[1] + ny * v[2])  # noqa: E731
    rows, cols, w = [], [], []
    for z in range(nz):
        for y in range(ny):
            for x in range(nx):
                if occ[z, y, x]:
                    continue
                for t, c in legal_moves(occ, (x, y, z)):
                    rows.append(idx((x, y, z)))
                    cols.append(idx(t))
                    w.append(c)
    n = nx * ny * nz
    m = coo_matrix((w, (rows, cols)), shape=(n, n)).tocsr()
    d = dijkstra(m, indices=idx(start))
    return float(d[idx(goal)])


def path_is_legal(occ, path):
    """Whether consecutive voxels of ``path`` are legal moves of each other."""
    path = [tuple(int(c) for c in p) for p in path]
    for a, b in zip(path, path[1:]):
        if b not in {t for t, _ in legal_moves(occ, a)}:
            return False
    return all(occ[p[2], p[1], p[0]] == 0 for p in path)


def path_length_cells(path):
    p = np.asarray(path, dtype=float)
    return float(np.sqrt((np.diff(p, axis=0) ** 2).sum(axis=1)).sum())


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
