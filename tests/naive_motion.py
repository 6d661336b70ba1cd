"""Slow, obvious references for the motion model (never imports uavfire's kernels).

- :func:`swept_voxels`: the voxels a centre-to-centre segment touches (the move rule's
  set, from reference.py).
- :func:`pitch_moves`: the primitive offsets within a reach whose pitch is in the limit.
- :func:`legal`: the move rule, :func:`reference.sweep_free` (written once, in reference.py).
- :func:`legal_mask`: :func:`legal` for every voxel at once.
- :func:`dijkstra_cost`: scipy's csgraph Dijkstra over the explicit move graph.
"""

from __future__ import annotations

import math
from itertools import product

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from reference import free_mask, sweep_free, swept_offsets


def swept_voxels(d) -> set:
    """The voxels the centre-to-centre segment of move ``d`` touches: the move rule's own
    set (:func:`reference.swept_offsets`, an exact slab test per voxel box)."""
    return set(swept_offsets(tuple(int(c) for c in d)))


def pitch_moves(max_pitch_deg: float, reach: int) -> set:
    out = set()
    for d in product(range(-reach, reach + 1), repeat=3):
        if d == (0, 0, 0) or math.gcd(math.gcd(abs(d[0]), abs(d[1])), abs(d[2])) != 1:
            continue
        h = math.hypot(d[0], d[1])
        if h == 0:
            if abs(d[2]) == 1:
                out.add(d)
            continue
        if math.degrees(math.atan(abs(d[2]) / h)) <= max_pitch_deg + 1e-9:
            out.add(d)
    return out


def legal(occ, v, d) -> bool:
    """The move rule: :func:`reference.sweep_free`, the one written-out rule every test uses
    (its voxel set is :func:`swept_voxels`, which ``test_motion`` compares with the package's
    supercover)."""
    return sweep_free(occ, tuple(int(c) for c in v), tuple(int(c) for c in d))


def legal_mask(occ, d):
    """:func:`legal` for every voxel at once: ``mask[z, y, x]`` is whether move ``d`` from
    ``(x, y, z)`` is legal (:func:`reference.free_mask` over :func:`swept_voxels`' offsets;
    the source is not checked)."""
    return free_mask(occ, tuple(swept_offsets(tuple(int(c) for c in d))))


def dijkstra_cost(occ, start, goal, moves, vertical="columns", takeoff_top_z=None, cost=None):
    """Least cost from ``start`` to ``goal`` (cells; ``cost(d)`` overrides the length) over the
    explicit move graph: an edge from every free voxel along every legal move
    (:func:`legal_mask`); with ``vertical="columns"`` a vertical move only in the start's
    column (up to ``takeoff_top_z``, default the grid top) and in the goal's column."""
    nz, ny, nx = occ.shape
    z, y, x = np.indices(occ.shape)
    top = nz - 1 if takeoff_top_z is None else takeoff_top_z
    rows, cols, w = [], [], []
    for d in moves:
        m = (occ == 0) & legal_mask(occ, d)
        if d[0] == 0 and d[1] == 0 and vertical == "columns":
            in_start = (x == start[0]) & (y == start[1]) & (np.maximum(z, z + d[2]) <= top)
            in_goal = (x == goal[0]) & (y == goal[1])
            m &= in_start | in_goal
        vz, vy, vx = np.nonzero(m)
        rows.append(vx + nx * (vy + ny * vz))
        cols.append((vx + d[0]) + nx * ((vy + d[1]) + ny * (vz + d[2])))
        w.append(np.full(vx.size, math.sqrt(sum(c * c for c in d)) if cost is None else cost(d), np.float64))
    n = nx * ny * nz
    graph = csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    i = lambda v: v[0] + nx * (v[1] + ny * v[2])  # noqa: E731
    dist = dijkstra(graph, indices=i(start))
    return float(dist[i(goal)])


def max_turn_deg(path) -> float:
    """Largest turn between the horizontal headings of consecutive non-vertical steps of a
    voxel path (vertical steps skipped), degrees; 0 for fewer than two headings."""
    p = [tuple(int(c) for c in v) for v in path]
    heads = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(p, p[1:]) if (b[0], b[1]) != (a[0], a[1])]
    worst = 0.0
    for (ux, uy), (vx, vy) in zip(heads, heads[1:]):
        cos = (ux * vx + uy * vy) / (math.hypot(ux, uy) * math.hypot(vx, vy))
        worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, cos)))))
    return worst
