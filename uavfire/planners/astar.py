"""Exact A* over the 26-connected voxel grid: the reference for optimality.

The kernel :func:`_astar_kernel` sees only flat arrays and scalars (a padded
occupancy with a blocked border, block offsets, the per-voxel search state and
the heap). :class:`AStar` validates the problem, keeps search buffers and the heap
alive across queries on the same grid (:class:`~uavfire.planners.common.StampedBuffers`,
so a query never clears O(grid) memory), calls the kernel and wraps the path.

Memory traffic per expansion decides the speed on large grids, so the per-voxel
state is two arrays, not three: ``g`` (float64) and one uint32 word packing the
generation stamp, the closed bit and the move that reached the voxel (12 bytes a
voxel instead of 13, and each relaxed neighbour touches two cache lines, not
three). The heap keeps each entry in one place (:func:`~uavfire.planners.heap.entry_heap_push`)
and is never grown inside the kernel. The order of expansions (heap keys, ties,
sift steps, move order) is exactly that of the C++ reference in
``benchmarks/cpp/astar_ref.cpp``, so both expand the same nodes
(``benchmarks/bench_astar_cpp.py`` compares their speed; docs/benchmarks.md).

Cost is path length (eq. 6) and the heuristic is the 3D octile distance, which is
consistent for 26-connected moves of length 1, sqrt 2, sqrt 3: every closed node
is final and lazy deletion in the heap is enough.
"""

from __future__ import annotations

import time

import numpy as np

from uavfire._numba import njit
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, VoxelGrid
from uavfire.planners.common import KernelCode, StampedBuffers, buffers_for, config_or_kwargs, octile_cells
from uavfire.planners.heap import entry_heap_grow, entry_heap_new, entry_heap_pop, entry_heap_push
from uavfire.planners.lattice import LatticeSearcher
from uavfire.problem import PlanResult, Problem, Status, finish_path, is_lattice
from uavfire.planners.configs import MAX_EXPANSIONS, AStarConfig  # noqa: F401 - re-exported

_DX, _DY, _DZ = (np.ascontiguousarray(MOVES[:, k]) for k in range(3))

# Move tables as globals: numba freezes them into the kernel as constants.
_REQ = MOVE_REQUIRED.astype(np.uint64)
_STEP = MOVE_CELLS.copy()


#: Low bits of a voxel's state word: the move that reached it (0..25), or START.
_MOVE_BITS = 5
_MOVE_MASK = np.uint32((1 << _MOVE_BITS) - 1)
#: the move field of the start voxel
START = 31
#: State-word values one query uses (StampedBuffers' ``states_per_gen``):
#: ``word = 64 gen + 32 closed + move``, so ``word >> 5`` is ``2 gen`` (open) or ``2 gen + 1`` (closed).
WORDS_PER_GEN = 64


#: the kernel's codes as plain ints: numba boxes a returned IntEnum member by calling the
#: enum (about 0.7 us, a quarter of a short MovingAI query); the callers compare ints alike
_OK, _RUNNING = int(KernelCode.OK), int(KernelCode.RUNNING)
_BUDGET, _UNREACHABLE = int(KernelCode.BUDGET), int(KernelCode.UNREACHABLE)


@njit
def trace_packed(t, word, offsets, out):
    """Write the padded indices from the start to ``t`` into ``out``; returns their number.

    Follows the move field of each state word. When ``out`` is too short nothing is
    written: the caller grows it to the returned length and calls again. A buffer the
    planner keeps instead of a new array per query: numba's boxing of a returned array
    was about 1 us of the 3 us a short MovingAI query took.
    """
    n = 1
    v = t
    while word[v] & _MOVE_MASK != START:
        v -= offsets[word[v] & _MOVE_MASK]
        n += 1
    if n > out.shape[0]:
        return n
    v = t
    for k in range(n - 1, -1, -1):
        out[k] = v
        if k:
            v -= offsets[word[v] & _MOVE_MASK]
    return n


@njit
def _relax(m, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size):
    """Relax move ``m`` from ``u``; push its target if it improved. Returns the heap size.

    ``tag`` is ``2 gen`` (this query's open tag; ``tag + 1`` is closed). The
    caller guarantees room for one more heap entry.
    """
    if blocked & _REQ[m]:
        return size
    # the offset from the move's constant components: no table load per move
    v = u + np.uint64(_DX[m] + _DY[m] * px + _DZ[m] * pxy)
    wv = word[v] >> _MOVE_BITS
    if wv == tag + 1:
        return size
    ng = gu + _STEP[m]
    if wv == tag and ng >= g[v]:
        return size
    g[v] = ng
    word[v] = (tag << _MOVE_BITS) | m
    nf = ng + octile_cells(abs(dx + _DX[m]), abs(dy + _DY[m]), abs(dz + _DZ[m]))
    return entry_heap_push(h, size, v, nf, ng)


@njit
def _astar_kernel(occ, px, py, block_off, block_bit, offsets, s, t, max_exp, g, word, gen, h, size, expansions,
                  path):
    """Exact A* from padded index ``s`` to ``t``, resumable when the heap fills.

    Parameters
    ----------
    occ : uint8[:]
        Padded occupancy (nonzero = blocked; the border is blocked).
    px, py : int
        Padded x and y extents (a move's flat offset is computed from them and the
        move's constant components; step lengths and required-free block bits
        come from the move tables, frozen into the kernel).
    block_off : uint64[27]
        Flat offset of each block bit (two's complement).
    block_bit : uint64[27]
        ``1 << b`` for each block bit (:data:`BLOCK_BITS`).
    offsets : uint64[26]
        Flat offset of each move of :data:`~uavfire.grid.MOVES` (two's
        complement), for tracing the path back.
    s, t : int
        Start and goal padded indices.
    max_exp : int
        Expansion budget.
    g : float64[:]
        Cost of each voxel seen in this query.
    word : uint32[:]
        Packed state of each voxel: ``64 gen + 32 closed + move`` (see
        :data:`WORDS_PER_GEN`; any other generation is unseen). One 4-byte word
        instead of a stamp and a parent array: a neighbour touches two arrays.
    gen : int
        This query's generation.
    h : float64[:]
        The entry heap (:func:`~uavfire.planners.heap.entry_heap_new`), allocated
        by the caller and never grown here: when fewer than 26 free entries are
        left the kernel returns ``RUNNING`` and the caller grows it and calls again.
    size, expansions : int
        0, 0 to start; the returned values to resume after ``RUNNING``.
    path : int64[:]
        Receives the padded indices from ``s`` to ``t`` when OK (:func:`trace_packed`).

    Returns
    -------
    code : int
        A :class:`KernelCode` value as an int: OK, UNREACHABLE, BUDGET or RUNNING
        (heap full: grow it and resume).
    expansions : int
    cost_cells : float
    size : int
        Heap entries in use (to resume).
    n_path : int
        Waypoints of the path when OK (written to ``path`` only if it has room), else 0.
    """
    # Unsigned indices: numba then emits no negative-index wraparound branch on
    # every array read. Offsets are passed as uint64 (two's complement), so
    # ``u + off`` wraps to the right neighbour.
    tag = np.uint32(2 * gen)
    closed = tag + np.uint32(1)
    pxu = np.uint64(px)
    pyu = np.uint64(py)
    pxy = px * py
    s = np.uint64(s)
    t = np.uint64(t)
    tx = np.int64(t % pxu)
    r = t // pxu
    ty = np.int64(r % pyu)
    tz = np.int64(r // pyu)
    room = h.shape[0] // 3 - 26
    if size == 0 and expansions == 0:
        sx = np.int64(s % pxu)
        r = s // pxu
        g[s] = 0.0
        word[s] = (tag << _MOVE_BITS) | START
        size = entry_heap_push(h, 0, s, octile_cells(abs(sx - tx), abs(np.int64(r % pyu) - ty),
                                                    abs(np.int64(r // pyu) - tz)), 0.0)

    while size > 0:
        # checked before the pop, so a resumed call continues exactly here
        if size > room:
            return _RUNNING, expansions, np.inf, size, 0
        u, _fu, gu, size = entry_heap_pop(h, size)
        wu = word[u]
        if wu >> _MOVE_BITS == closed:
            continue
        word[u] = wu | np.uint32(1 << _MOVE_BITS)
        expansions += 1
        if u == t:
            return _OK, expansions, gu, size, trace_packed(t, word, offsets, path)
        if expansions >= max_exp:
            return _BUDGET, expansions, np.inf, size, 0

        # The bits come from an argument array, not ``1 << b``: with constant bits
        # LLVM splits the mask into 27 flags spilled to the stack and rebuilds
        # parts of it for every move (measured ~10 % of the search).
        blocked = np.uint64(0)
        for b in range(27):
            if occ[u + block_off[b]] != 0:
                blocked |= block_bit[b]
        # offsets to the goal: three live values instead of six for the heuristic
        r = u // pxu
        dx = np.int64(u - r * pxu) - tx
        dy = np.int64(r % pyu) - ty
        dz = np.int64(r // pyu) - tz
        # The 26 moves as straight-line code: with a literal move number each
        # call folds its offsets, mask and step length to constants, which
        # measured about 2x faster than a loop over the move tables.
        size = _relax(0, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(1, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(2, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(3, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(4, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(5, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(6, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(7, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(8, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(9, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(10, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(11, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(12, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(13, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(14, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(15, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(16, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(17, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(18, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(19, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(20, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(21, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(22, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(23, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(24, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
        size = _relax(25, blocked, u, gu, dx, dy, dz, px, pxy, g, word, tag, h, size)
    return _UNREACHABLE, expansions, np.inf, size, 0


def search_buffers(grid: VoxelGrid) -> StampedBuffers:
    """A* buffers: ``g`` (cost) and the packed ``state`` word (generation, closed, move)."""
    return StampedBuffers(grid, WORDS_PER_GEN, g=np.float64)  # g is read only where the word is this query's


#: ``1 << b`` for each block bit ``b``, passed to the kernel as data (see the mask loop there)
BLOCK_BITS = np.uint64(1) << np.arange(27, dtype=np.uint64)

#: Heap entries a planner starts with; it doubles (outside the kernel) when a query needs more.
HEAP_START = 1 << 14

#: Waypoints the path buffer starts with; it grows when a path needs more.
PATH_START = 1 << 10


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
        self._heap = entry_heap_new(HEAP_START)
        self._path = np.empty(PATH_START, np.int64)
        self._lattice = LatticeSearcher()

    @classmethod
    def from_config(cls, cfg: AStarConfig) -> "AStar":
        return cls(cfg)

    def buffers(self, grid: VoxelGrid) -> StampedBuffers:
        buf = buffers_for(self._buf, grid, search_buffers)
        if buf is not self._buf:
            pg = grid.padded
            # what every query passes to the kernel, looked up once per grid: on
            # the 10 000 short MovingAI queries the wrapper's own time counts
            self._args = (pg.occ, pg.px, pg.py, pg.block_offsets_u, BLOCK_BITS, pg.offsets_u, buf.g, buf.state)
            self._buf = buf
        return buf

    def search(self, grid: VoxelGrid, start, goal):
        """Run the kernel; returns ``(code, expansions, cost_cells, padded_path)``.

        ``code`` is a :class:`KernelCode` value as a plain int, ``padded_path`` the padded
        indices from start to goal (a new array) when the code is OK, else None.
        """
        buf = self._buf
        if buf is None or buf.grid is not grid:  # buffers_for, inlined: the wrapper's time counts
            buf = self.buffers(grid)
        gen = buf.next_gen()
        occ, px, py, block_u, bits, offsets_u, g, word = self._args
        s = start[0] + 1 + px * (start[1] + 1 + py * (start[2] + 1))  # PaddedGrid.index, inlined
        t = goal[0] + 1 + px * (goal[1] + 1 + py * (goal[2] + 1))
        h = self._heap
        out = self._path
        size = exp = 0
        while True:
            code, exp, cost, size, n = _astar_kernel(occ, px, py, block_u, bits, offsets_u, s, t,
                                                     int(self.cfg.max_expansions), g, word, gen, h, size, exp, out)
            if code != _RUNNING:
                break
            h = self._heap = entry_heap_grow(h, size, h.shape[0] // 3)  # heap full: double it, resume
        if code != _OK:
            return code, exp, cost, None
        if n > out.shape[0]:  # a path longer than any before: grow the buffer, trace again
            out = self._path = np.empty(max(n, 2 * out.shape[0]), np.int64)
            trace_packed(t, word, offsets_u, out)
        return code, exp, cost, out[:n].copy()  # a copy: the buffer is the next query's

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
