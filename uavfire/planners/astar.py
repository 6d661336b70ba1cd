"""Exact A* over the 26-connected voxel grid: the reference for optimality.

The kernel :func:`_astar_kernel` sees only flat arrays and scalars (a padded
occupancy with a blocked border, move offsets, step lengths and the required-free
block mask of each move). :class:`AStar` validates the problem, keeps search
buffers alive across queries on the same grid (:class:`~uavfire.planners.common.StampedBuffers`,
so a query never clears O(grid) memory), calls the kernel and wraps the path.

Cost is path length (eq. 6) and the heuristic is the 3D octile distance, which is
consistent for 26-connected moves of length 1, sqrt 2, sqrt 3: every closed node
is final and lazy deletion in the heap is enough.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from uavfire._numba import njit
from uavfire.errors import check_int
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, VoxelGrid
from uavfire.planners.common import KernelCode, StampedBuffers, buffers_for, config_or_kwargs, octile_cells, trace_back
from uavfire.planners.heap import heap_new, heap_pop, heap_push, heap_reserve
from uavfire.planners.lattice import LatticeSearcher
from uavfire.problem import PlanResult, Problem, Status, finish_path, is_lattice

_DX, _DY, _DZ = (np.ascontiguousarray(MOVES[:, k]) for k in range(3))

# Move tables as globals: numba freezes them into the kernel as constants.
_REQ = MOVE_REQUIRED.copy()
_STEP = MOVE_CELLS.copy()


@njit
def _try_move(m, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size):
    """Relax move ``m`` from ``u``; push its target if it improved. Returns the heap size.

    The caller guarantees room for one more heap entry.
    """
    if blocked & _REQ[m]:
        return size
    v = u + offsets[m]
    sv = state[v]
    if sv == closed:
        return size
    ng = gu + _STEP[m]
    if sv == seen and ng >= g[v]:
        return size
    g[v] = ng
    pmove[v] = m
    state[v] = seen
    nf = ng + octile_cells(abs(ux + _DX[m] - tx), abs(uy + _DY[m] - ty), abs(uz + _DZ[m] - tz))
    return heap_push(hn, hk, size, v, nf, ng)


@njit
def _astar_kernel(occ, px, py, offsets, block_off, s, t, max_exp, g, pmove, state, gen):
    """Exact A* from padded index ``s`` to ``t``.

    Parameters
    ----------
    occ : uint8[:]
        Padded occupancy (nonzero = blocked; the border is blocked).
    px, py : int
        Padded x and y extents.
    offsets : uint64[26]
        Flat offset of each move of :data:`~uavfire.grid.MOVES` (negative
        offsets in two's complement). Step lengths and required-free block bits
        come from the move tables, frozen into the kernel.
    block_off : uint64[27]
        Flat offset of each block bit (two's complement).
    s, t : int
        Start and goal padded indices.
    max_exp : int
        Expansion budget.
    g : float64[:], pmove : uint8[:], state : uint32[:]
        Per-voxel buffers; ``state == 2 gen`` marks open, ``2 gen + 1`` closed,
        anything else unseen. ``pmove`` holds the move that reached the voxel.
    gen : int
        This query's generation.

    Returns
    -------
    code : KernelCode
        OK, UNREACHABLE or BUDGET.
    expansions : int
    cost_cells : float
    """
    # Unsigned indices: numba then emits no negative-index wraparound branch on
    # every array read. Offsets are passed as uint64 (two's complement), so
    # ``u + off`` wraps to the right neighbour.
    seen = np.uint32(2 * gen)
    closed = np.uint32(2 * gen + 1)
    pxu = np.uint64(px)
    pyu = np.uint64(py)
    s = np.uint64(s)
    t = np.uint64(t)
    tx = np.int64(t % pxu)
    r = t // pxu
    ty = np.int64(r % pyu)
    tz = np.int64(r // pyu)

    # the heap of (f, g, node), ties to the larger g (uavfire.planners.heap)
    hn, hk = heap_new(4096)
    sx = np.int64(s % pxu)
    r = s // pxu
    g[s] = 0.0
    state[s] = seen
    pmove[s] = 255
    size = heap_push(hn, hk, 0, s, octile_cells(abs(sx - tx), abs(np.int64(r % pyu) - ty), abs(np.int64(r // pyu) - tz)),
                     0.0)
    expansions = 0

    while size > 0:
        u, _fu, gu, size = heap_pop(hn, hk, size)
        if state[u] == closed:
            continue
        state[u] = closed
        expansions += 1
        if u == t:
            return KernelCode.OK, expansions, gu
        if expansions >= max_exp:
            return KernelCode.BUDGET, expansions, np.inf

        blocked = 0
        for b in range(27):
            if occ[u + block_off[b]] != 0:
                blocked |= 1 << b
        ux = np.int64(u % pxu)
        r = u // pxu
        uy = np.int64(r % pyu)
        uz = np.int64(r // pyu)
        # make room for this expansion's pushes once, so a push never allocates
        if size + 26 > hn.shape[0]:  # rare: the call returns (refcounted) arrays
            hn, hk = heap_reserve(hn, hk, size, 26)
        # The 26 moves as straight-line code: with a literal move number each
        # call folds its offsets, mask and step length to constants, which
        # measured about 2x faster than a loop over the move tables.
        size = _try_move(0, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(1, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(2, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(3, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(4, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(5, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(6, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(7, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(8, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(9, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(10, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(11, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(12, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(13, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(14, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(15, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(16, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(17, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(18, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(19, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(20, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(21, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(22, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(23, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(24, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
        size = _try_move(25, blocked, u, gu, ux, uy, uz, tx, ty, tz, offsets, state, g, pmove, seen, closed, hn, hk, size)
    return KernelCode.UNREACHABLE, expansions, np.inf


def search_buffers(grid: VoxelGrid) -> StampedBuffers:
    """A* buffers: ``g`` (cost), ``pmove`` (move that reached the voxel), two states per query."""
    return StampedBuffers(grid, 2, g=np.float64, pmove=np.uint8)


#: the largest expansion budget (docs/planners.md "Allowed values"): beyond every voxel
#: of the largest grid uavfire builds, so it never cuts a search that could finish
MAX_EXPANSIONS = 10**12


@dataclass
class AStarConfig:
    """``conf/planner/astar.yaml``."""

    name: str = "astar"
    #: expansion budget; exhausting it ends the query with status ``timeout``
    max_expansions: int = 200_000_000

    def __post_init__(self):
        check_int("planner.max_expansions", self.max_expansions, 1, MAX_EXPANSIONS)


class AStar:
    """Exact A* planner (minimum path length, eq. 6).

    Parameters
    ----------
    cfg : AStarConfig, optional
        The expansion budget; keyword arguments build one. A query that exhausts
        the budget ends with status ``timeout``.
    """

    name = "astar"

    def __init__(self, cfg: AStarConfig | None = None, **kw):
        self.cfg = config_or_kwargs(AStarConfig, cfg, kw)
        self._buf: StampedBuffers | None = None
        self._lattice = LatticeSearcher()

    @classmethod
    def from_config(cls, cfg: AStarConfig) -> "AStar":
        return cls(cfg)

    def buffers(self, grid: VoxelGrid) -> StampedBuffers:
        self._buf = buffers_for(self._buf, grid, search_buffers)
        return self._buf

    def search(self, grid: VoxelGrid, start, goal):
        """Run the kernel; returns ``(code, expansions, cost_cells, padded_path)``."""
        pg = grid.padded
        buf = self.buffers(grid)
        gen = buf.next_gen()
        code, exp, cost = _astar_kernel(
            pg.occ, pg.px, pg.py, pg.offsets_u, pg.block_offsets_u, pg.index(start), pg.index(goal),
            int(self.cfg.max_expansions), buf.g, buf.pmove, buf.state, gen,
        )
        path = trace_back(pg.index(goal), buf.pmove, pg.offsets) if code == KernelCode.OK else None
        return code, exp, cost, path

    def plan(self, problem: Problem) -> PlanResult:
        t0 = time.perf_counter()
        err = problem.input_error()
        if err:
            return PlanResult(Status.INVALID_INPUT, message=err)
        if is_lattice(problem):  # a generated move set (pitch_limited): the lattice kernel
            code, exp, _d, _cost, path = self._lattice.run(problem, max_expansions=self.cfg.max_expansions)
        else:
            code, exp, _cost, ppath = self.search(problem.grid, problem.start, problem.goal)
        runtime = time.perf_counter() - t0
        code = KernelCode(code)
        if code != KernelCode.OK:
            why = (f"goal {problem.goal} is not reachable from {problem.start}" if code == KernelCode.UNREACHABLE
                   else f"expansion budget {self.cfg.max_expansions} exhausted")
            return PlanResult(code.status, iterations=exp, converge_iter=exp, runtime_s=runtime, message=why)
        if not is_lattice(problem):
            path = problem.grid.padded.unravel(ppath)
        return finish_path(problem, path, iterations=exp, converge_iter=exp, runtime_s=runtime)
