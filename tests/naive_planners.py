"""Slow, obvious references for what is specific to one planner (layout: see reference.py).

Improved A*'s eq. 16 search and its reduced neighbourhood, APF's distance field, and
the random test cities. Nothing here imports a kernel or ``uavfire.planners``: these
are independent re-statements of the rules (docs/planners.md) in plain Python, built
on the move rule and the searches of :mod:`reference`, used as oracles on small grids.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np

from reference import GRID26, box_free, move_time_s, shortest_path

MOVES = GRID26


def least_cost(start, goal, cell_m, speeds, a0, b0, a1, b1):
    """The schedule's progress unit: the heuristic at the start at the cheaper weights."""
    return heuristic_ref(start, goal, cell_m, speeds, min(a0, a1), min(b0, b1))


def weights_at(g, c0, a0, b0, a1, b1, linear):
    """Eq. 16 schedule: weights interpolated by progress = cost paid so far ``g`` over ``c0``."""
    if not linear:
        return a0, b0
    p = 1.0 if c0 <= 0 else min(1.0, max(0.0, g / c0))
    return a0 + (a1 - a0) * p, b0 + (b1 - b0) * p


def edge_cost(g, m, c0, cell_m, speeds, a0, b0, a1, b1, linear):
    a, b = weights_at(g, c0, a0, b0, a1, b1, linear)
    length = cell_m * math.sqrt(m[0] ** 2 + m[1] ** 2 + m[2] ** 2)
    return a * length + b * move_time_s(m, cell_m, *speeds)


def dijkstra_ref(occ, start, goal, cell_m=1.0, speeds=(23.0, 6.0, 5.0), a0=1.0, b0=0.0, a1=None, b1=None,
                 linear=False):
    """Optimal eq. 16 cost (``g`` only, no heuristic) by heapq Dijkstra; inf if unreachable."""
    a1 = a0 if a1 is None else a1
    b1 = b0 if b1 is None else b1
    start, goal = tuple(start), tuple(goal)
    c0 = least_cost(start, goal, cell_m, speeds, a0, b0, a1, b1)

    def cost(u, m, g):
        return edge_cost(g, m, c0, cell_m, speeds, a0, b0, a1, b1, linear)

    return shortest_path(occ, start, goal, cost=cost)[0]


def _octile(a):
    a = sorted((abs(c) for c in a), reverse=True) + [0, 0]
    return a[0] + (math.sqrt(2) - 1) * a[1] + (math.sqrt(3) - math.sqrt(2)) * a[2]


def heuristic_ref(v, goal, cell_m, speeds, a_h, b_h):
    """``a_h C1n + b_h C2n``: octile length, and the least time without obstacles under the speed
    envelope: each of the |dz| layer moves takes a cell over the climb (descent) rate and carries up
    to a cell of each horizontal axis along, the rest flies level at cruise (while both vertical
    rates are at most cruise / sqrt 2; else the larger of the two parts' own bounds)."""
    cruise, ascent, descent = speeds
    d = [goal[k] - v[k] for k in range(3)]
    h = a_h * cell_m * _octile(d)
    if b_h > 0:
        az = abs(d[2])
        if max(ascent, descent) * math.sqrt(2) <= cruise:
            vz = ascent if d[2] > 0 else descent
            rest = [max(abs(d[0]) - az, 0), max(abs(d[1]) - az, 0), 0]
            h += b_h * cell_m * (az / vz + _octile(rest) / cruise)
        else:
            h += b_h * cell_m * max(az / max(ascent, descent), _octile([d[0], d[1], 0]) / cruise)
    return h


def reduced_moves(v, goal, cone_deg):
    """Moves kept by the reduced neighbourhood: altitude hold / toward goal z, heading cone."""
    hx, hy, hz = (goal[k] - v[k] for k in range(3))
    hn = math.hypot(hx, hy)
    cos_cone = math.cos(math.radians(cone_deg))
    out = []
    for m in MOVES:
        if m[2] != 0 and (hz == 0 or (m[2] > 0) != (hz > 0)):
            continue
        if (m[0] or m[1]) and hn > 0:
            if m[0] * hx + m[1] * hy < cos_cone * math.hypot(m[0], m[1]) * hn - 1e-9:
                continue
        out.append(m)
    return out


def open_space(occ, v) -> bool:
    """Whether the whole 3x3x3 block around ``v`` is inside the grid and free."""
    nz, ny, nx = occ.shape
    for d in itertools.product((-1, 0, 1), repeat=3):
        x, y, z = v[0] + d[0], v[1] + d[1], v[2] + d[2]
        if not (0 <= x < nx and 0 <= y < ny and 0 <= z < nz) or occ[z, y, x] != 0:
            return False
    return True


def improved_astar_ref(occ, start, goal, cell_m=1.0, speeds=(23.0, 6.0, 5.0), a0=1.0, b0=0.0, a1=None, b1=None,
                       linear=False, h_weight=1.0, reduced=False, cone_deg=135.0, penalty_cells=0.0,
                       h_now=False):
    """The improved A* evaluation (eq. 16) with heapq; returns ``(cost, path)`` or ``(inf, None)``.

    Same rules as the kernel: no reopening of closed voxels, the reduced
    neighbourhood in open space with the rest deferred at key ``f + penalty`` (``f``
    for a dead end), full neighbourhood next to obstacles. ``h_now``: the bound still to
    go is weighted with the a, b of the schedule at the voxel's own cost (eq. 16 as
    written), otherwise with the schedule's smallest a, b.
    """
    a1 = a0 if a1 is None else a1
    b1 = b0 if b1 is None else b1
    start, goal = tuple(start), tuple(goal)
    a_h = min(a0, a1) if linear else a0
    b_h = min(b0, b1) if linear else b0
    c0 = least_cost(start, goal, cell_m, speeds, a0, b0, a1, b1)
    penalty = penalty_cells * h_weight * cell_m * min(a0 + b0 / speeds[0], a1 + b1 / speeds[0])
    g = {start: 0.0}
    parent = {start: None}
    closed = {}  # voxel -> "half" | "full"
    tie = itertools.count()
    h0 = h_weight * heuristic_ref(start, goal, cell_m, speeds, *((a0, b0) if h_now else (a_h, b_h)))
    heap = [(h0, 0.0, next(tie), start, False)]
    while heap:
        f, _ng, _, u, rest = heapq.heappop(heap)
        if rest:
            if closed.get(u) != "half":
                continue
            closed[u] = "full"
        else:
            if u in closed:
                continue
            if u == goal:
                path = []
                while u is not None:
                    path.append(u)
                    u = parent[u]
                return g[goal], path[::-1]
        moves_legal = [m for m in MOVES if box_free(occ, u, m)]
        kept = reduced_moves(u, goal, cone_deg) if reduced and open_space(occ, u) else MOVES
        if rest:
            todo = [m for m in moves_legal if m not in kept]
        else:
            todo = [m for m in moves_legal if m in kept]
            left = [m for m in moves_legal if m not in kept]
            closed[u] = "half" if left else "full"
        pushed = 0
        for m in todo:
            v = (u[0] + m[0], u[1] + m[1], u[2] + m[2])
            if v in closed:
                continue
            ng = g[u] + edge_cost(g[u], m, c0, cell_m, speeds, a0, b0, a1, b1, linear)
            if ng >= g.get(v, math.inf):
                continue
            g[v] = ng
            parent[v] = u
            wv = weights_at(ng, c0, a0, b0, a1, b1, linear) if h_now else (a_h, b_h)
            nf = ng + h_weight * heuristic_ref(v, goal, cell_m, speeds, *wv)
            heapq.heappush(heap, (nf, -ng, next(tie), v, False))
            pushed += 1
        if not rest and closed[u] == "half":
            heapq.heappush(heap, (f + (penalty if pushed else 0.0), -g[u], next(tie), u, True))
    return math.inf, None


def distance_field_ref(occ) -> np.ndarray:
    """Brute-force distance (cells) from each voxel centre to the nearest blocked voxel centre,
    counting the one-voxel ring outside the grid as blocked; shape of ``occ``."""
    nz, ny, nx = occ.shape
    blocked = [(x, y, z) for z in range(-1, nz + 1) for y in range(-1, ny + 1) for x in range(-1, nx + 1)
               if not (0 <= x < nx and 0 <= y < ny and 0 <= z < nz) or occ[z, y, x] != 0]
    b = np.array(blocked, float)
    out = np.zeros(occ.shape)
    for z in range(nz):
        for y in range(ny):
            for x in range(nx):
                if occ[z, y, x] == 0:
                    out[z, y, x] = np.sqrt(((b - (x, y, z)) ** 2).sum(axis=1)).min()
    return out


def random_city(seed, nx=14, ny=14, nz=6, boxes=8, max_side=5) -> np.ndarray:
    """A small city-like occupancy: random box buildings standing on the ground."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((nz, ny, nx), np.uint8)
    for _ in range(boxes):
        x, y = rng.integers(0, nx - 1), rng.integers(0, ny - 1)
        w, d = rng.integers(1, max_side + 1, 2)
        h = rng.integers(1, nz + 1)
        occ[:h, y:y + d, x:x + w] = 1
    return occ


def random_blocks(seed, shape=(4, 6, 6), density=0.4):
    """``(occ, start, goal)``: voxels blocked at random with ``density`` and two distinct
    free voxels; at 40 % about one pair in fifteen is unreachable, often through free
    pockets that touch only at an edge or a corner (joined in 26- but not 6-connectivity)."""
    rng = np.random.default_rng(seed)
    occ = (rng.random(shape) < density).astype(np.uint8)
    free = np.argwhere(occ == 0)[:, ::-1]
    i, j = rng.choice(len(free), 2, replace=False)
    return occ, tuple(int(c) for c in free[i]), tuple(int(c) for c in free[j])


def corner_touching_pockets():
    """Grids whose two free voxels touch only along an edge (2D) or at a corner (3D):
    no legal move joins them under the no-corner-cutting rule."""
    edge = np.ones((1, 2, 2), np.uint8)
    edge[0, 0, 0] = edge[0, 1, 1] = 0
    corner = np.ones((2, 2, 2), np.uint8)
    corner[0, 0, 0] = corner[1, 1, 1] = 0
    return [(edge, (0, 0, 0), (1, 1, 0)), (corner, (0, 0, 0), (1, 1, 1))]


def random_free_voxel(occ, rng):
    z, y, x = np.nonzero(occ == 0)
    k = rng.integers(len(x))
    return (int(x[k]), int(y[k]), int(z[k]))
