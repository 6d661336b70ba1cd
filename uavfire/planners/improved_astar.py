"""Improved A* (eq. 16): weighted distance + time cost, scheduled weights, reduced neighbourhood.

The evaluation of a voxel ``v`` is eq. 16,

    f(v) = a [C1m(v) + w C1n(v)] + b [C2m(v) + w C2n(v)],

with ``C1m`` the path length flown so far (metres), ``C2m`` its flight time (seconds,
eq. 8-9 speeds), ``C1n`` and ``C2n`` lower bounds of the remaining length and time,
and ``w >= 1`` the heuristic weight (``w = 1`` keeps the search optimal for its cost).
The kernel :func:`_improved_kernel` keeps one accumulated cost per voxel,
``g = sum over steps of a(p) len_m + b(p) time_s``, where ``p`` is the flight progress
of the step's source voxel; with a constant schedule ``g = a C1m + b C2m`` exactly.

Reduced neighbourhood (``neighbourhood: reduced``): a voxel in open space (its 3x3x3
block free) is first expanded with the moves that head toward the goal and hold (or
approach) the goal's altitude; the remaining legal moves are deferred, not dropped.
A voxel next to an obstacle is expanded with all 26 moves at once. The voxel goes back into the open
list with key ``f + restore_penalty`` (``f`` when the reduced moves produced no
successor) and, when popped again, is expanded with the rest of its 26
neighbourhood. Every reached voxel is therefore eventually fully expanded, and the
search finds a path whenever exact A* does. ``docs/planners.md`` states the rules.
"""

from __future__ import annotations

import math
import time

import numpy as np

from uavfire._numba import njit
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, MOVES, SQRT2, VoxelGrid

from uavfire.planners.common import KernelCode, StampedBuffers, buffers_for, config_or_kwargs, octile_cells, trace_back
from uavfire.planners.heap import heap_new, heap_pop, heap_push, heap_reserve
from uavfire.planners.lattice import LatticeSearcher
from uavfire.problem import PlanResult, Problem, Status, finish_path, is_lattice
from uavfire.planners.configs import (HEURISTIC_WEIGHTS, MAX_EXPANSIONS, MAX_WEIGHT, NEIGHBOURHOODS,  # noqa: F401 - re-exported
                                      SCHEDULES, ImprovedAStarConfig)

_DX, _DY, _DZ = (np.ascontiguousarray(MOVES[:, k]) for k in range(3))
#: heap entries with this bit set are deferred (rest-of-neighbourhood) expansions
_DEFER = np.uint64(1) << np.uint64(63)
_ALL_MOVES = (1 << 26) - 1


@njit
def _octile2(ax, ay):
    """2D octile distance in cells."""
    if ax < ay:
        ax, ay = ay, ax
    return ax + (SQRT2 - 1.0) * ay


@njit
def _heuristic(ddx, ddy, ddz, cell_m, v_cruise, v_asc, v_desc, split_time, a_h, b_h):
    """``a_h C1n + b_h C2n`` from a voxel ``(ddx, ddy, ddz)`` cells short of the goal.

    ``C1n`` is the 3D octile length (metres). ``C2n`` is, with ``split_time``, the exact
    obstacle-free minimum time under the speed envelope of eq. 8-9
    (:meth:`UAVSpec.segment_times_s`): a move that changes z by one layer takes one cell
    over the climb or descent speed whatever its horizontal part when both vertical
    speeds are at most cruise / sqrt 2 (the wrapper checks this), so |dz| such moves take
    up to |dz| cells of each horizontal axis along and the rest flies level at cruise:
    ``|dz| / v_z + octile_xy(max(|dx| - |dz|, 0), max(|dy| - |dz|, 0)) / v_cruise``.
    Otherwise ``max(|dz| / max(v_asc, v_desc), octile_xy / v_cruise)``. Both are distances in a
    relaxed graph or a maximum of such, hence consistent.
    """
    ax = abs(ddx)
    ay = abs(ddy)
    az = abs(ddz)
    h = 0.0
    if a_h > 0.0:
        h += a_h * cell_m * octile_cells(ax, ay, az)
    if b_h > 0.0:
        if split_time:
            vz = v_asc if ddz > 0 else v_desc
            h += b_h * cell_m * (az / vz + _octile2(max(ax - az, 0), max(ay - az, 0)) / v_cruise)
        else:
            h += b_h * cell_m * max(az / max(v_asc, v_desc), _octile2(ax, ay) / v_cruise)
    return h


@njit
def _reduced_mask(hx, hy, hz, dxs, dys, dzs, cos_cone):
    """Bit mask of the moves kept by the reduced neighbourhood.

    A move is kept when (i) its vertical part is zero or has the sign of the goal's
    height difference ``hz`` (no vertical move when the goal is at this altitude:
    altitude hold), and (ii) its horizontal part is zero, the goal is straight above
    or below, or the angle between the horizontal part and the horizontal heading
    to the goal is at most the cone half-angle.
    """
    hn = math.sqrt(hx * hx + hy * hy)
    mask = 0
    for m in range(26):
        dz = dzs[m]
        if dz != 0 and (hz == 0 or (dz > 0) != (hz > 0)):
            continue
        dx = dxs[m]
        dy = dys[m]
        if (dx != 0 or dy != 0) and hn > 0.0:
            mn = math.sqrt(dx * dx + dy * dy)
            if dx * hx + dy * hy < cos_cone * mn * hn - 1e-9:
                continue
        mask |= 1 << m
    return mask


@njit
def _improved_kernel(occ, px, py, offsets, dxs, dys, dzs, req, block_off, s, t, max_exp, g, pmove, state, gen,
                     len_m, time_s, cell_m, v_cruise, v_asc, v_desc, split_time,
                     a0, b0, a1, b1, linear, c0, h_weight, reduced, cos_cone, penalty, h_now):
    """Improved A* (eq. 16) from padded index ``s`` to ``t``.

    Parameters
    ----------
    occ, px, py, offsets, dxs, dys, dzs, req, block_off, s, t, max_exp
        As for :func:`uavfire.planners.astar._astar_kernel`.
    g : float64[:], pmove : uint8[:], state : uint32[:]
        Per-voxel buffers. ``state`` is ``4 gen`` open, ``4 gen + 1`` expanded with
        the reduced moves only (the rest deferred), ``4 gen + 2`` fully expanded.
    gen : int
        This query's generation.
    len_m, time_s : float64[26]
        Length (metres) and flight time (seconds, the envelope of eq. 8-9) of each move, in the
        cost unit of the call (the wrapper passes both divided by ``cell_m``).
    cell_m, v_cruise, v_asc, v_desc : float
        Cell edge in that unit (the wrapper passes 1) and the UAV's level, climb and
        descent speeds (m/s).
    split_time : bool
        Time heuristic mode (see :func:`_heuristic`).
    a0, b0, a1, b1 : float
        Weights at flight progress 0 and 1; ``linear`` interpolates between them.
    c0 : float
        The least total cost (the unweighted heuristic at the start); progress
        ``p = g(v) / c0`` (:func:`uavfire.planners.lattice.lattice_kernel` says why).
    h_weight : float
        Heuristic weight ``w >= 1``.
    reduced : bool
        Use the reduced neighbourhood with deferred full expansion.
    cos_cone : float
        Cosine of the heading cone half-angle.
    penalty : float
        Key increment (cost units) of a deferred expansion.
    h_now : bool
        Weight ``C1n`` and ``C2n`` with the ``a``, ``b`` in force at the voxel's own
        progress (eq. 16 as written) instead of the schedule's smallest weights.

    Returns
    -------
    code : KernelCode
        OK, UNREACHABLE or BUDGET.
    expansions, deferred_expansions : int
    cost : float

    Notes
    -----
    eq. 16. Closed voxels are never reopened, so with ``h_weight > 1`` or the
    reduced neighbourhood the cost is an upper bound, not the optimum.
    """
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
    # admissible weights for the heuristic: the smallest each weight gets
    a_h = min(a0, a1) if linear else a0
    b_h = min(b0, b1) if linear else b0
    hw_a = h_weight * a_h
    hw_b = h_weight * b_h
    h0_a = h_weight * a0 if h_now else hw_a  # at the start the weights in force are a0, b0
    h0_b = h_weight * b0 if h_now else hw_b

    hn, hk = heap_new(4096)  # (f, g, entry), ties to the larger g (uavfire.planners.heap)
    sx = np.int64(s % pxu)
    r = s // pxu
    g[s] = 0.0
    state[s] = open_s
    pmove[s] = 255
    size = heap_push(hn, hk, 0, s, _heuristic(tx - sx, ty - np.int64(r % pyu), tz - np.int64(r // pyu),
                                              cell_m, v_cruise, v_asc, v_desc, split_time, h0_a, h0_b), 0.0)
    expansions = 0
    deferred = 0

    while size > 0:
        entry, fu, gu, size = heap_pop(hn, hk, size)
        is_rest = (entry & _DEFER) != 0
        u = entry & ~_DEFER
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
                return KernelCode.OK, expansions + 1, deferred, gu
        expansions += 1
        if expansions >= max_exp:
            return KernelCode.BUDGET, expansions, deferred, np.inf

        blocked = 0
        for b in range(27):
            if occ[u + block_off[b]] != 0:
                blocked |= 1 << b
        legal = 0
        for m in range(26):
            if not (blocked & req[m]):
                legal |= 1 << m
        ux = np.int64(u % pxu)
        r = u // pxu
        uy = np.int64(r % pyu)
        uz = np.int64(r // pyu)
        if reduced and blocked == 0:
            kept = _reduced_mask(tx - ux, ty - uy, tz - uz, dxs, dys, dzs, cos_cone)
        else:
            kept = _ALL_MOVES
        if is_rest:
            moves = legal & ~kept
        else:
            moves = legal & kept
            rest = legal & ~kept
            if rest == 0:
                state[u] = full
            else:
                state[u] = half

        # weights in force on the steps out of u (eq. 16 schedule)
        if linear:
            p = gu / c0 if c0 > 0.0 else 1.0
            p = min(1.0, max(0.0, p))
            au = a0 + (a1 - a0) * p
            bu = b0 + (b1 - b0) * p
        else:
            au = a0
            bu = b0

        if size + 27 > hn.shape[0]:  # the moves and a deferred entry: no allocation below
            hn, hk = heap_reserve(hn, hk, size, 27)
        pushed = 0
        for m in range(26):
            if not (moves >> m) & 1:
                continue
            v = u + offsets[m]
            sv = state[v]
            if sv == half or sv == full:
                continue
            ng = gu + au * len_m[m] + bu * time_s[m]
            if sv == open_s and ng >= g[v]:
                continue
            g[v] = ng
            pmove[v] = m
            state[v] = open_s
            ha = hw_a
            hb = hw_b
            if h_now:
                ha = h_weight * a0
                hb = h_weight * b0
                if linear:
                    pv = ng / c0 if c0 > 0.0 else 1.0
                    pv = min(1.0, max(0.0, pv))
                    ha = h_weight * (a0 + (a1 - a0) * pv)
                    hb = h_weight * (b0 + (b1 - b0) * pv)
            nf = ng + _heuristic(tx - ux - dxs[m], ty - uy - dys[m], tz - uz - dzs[m],
                                 cell_m, v_cruise, v_asc, v_desc, split_time, ha, hb)
            pushed += 1
            size = heap_push(hn, hk, size, v, nf, ng)

        if not is_rest and state[u] == half:
            # defer the rest of the neighbourhood; a dead end restores it at once
            nf = fu + penalty if pushed > 0 else fu
            size = heap_push(hn, hk, size, u | _DEFER, nf, gu)
    return KernelCode.UNREACHABLE, expansions, deferred, np.inf


def improved_buffers(grid: VoxelGrid) -> StampedBuffers:
    """Improved A* buffers: ``g``, ``pmove`` and three states per query (see the kernel)."""
    return StampedBuffers(grid, 4, g=np.float64, pmove=np.uint8)


class ImprovedAStar:
    """Improved A* planner (eq. 16).

    Parameters
    ----------
    cfg : ImprovedAStarConfig, optional
        Weights, schedule, neighbourhood and budget; keyword arguments build one.

    Notes
    -----
    eq. 16 with eq. 6 (length) and eq. 8-9 (time). The weights are the planner's
    config (``planner.a``, ``planner.b``).
    """

    name = "improved_astar"

    def __init__(self, cfg: ImprovedAStarConfig | None = None, **kw):
        self.cfg = config_or_kwargs(ImprovedAStarConfig, cfg, kw)
        self._buf: StampedBuffers | None = None
        self._lattice = LatticeSearcher()

    @classmethod
    def from_config(cls, cfg: ImprovedAStarConfig) -> "ImprovedAStar":
        return cls(cfg)

    def buffers(self, grid: VoxelGrid) -> StampedBuffers:
        self._buf = buffers_for(self._buf, grid, improved_buffers)
        return self._buf

    def search(self, problem: Problem):
        """Run the kernel; returns ``(code, expansions, deferred, cost, padded_path)``.

        ``cost`` is the eq. 16 cost ``sum a(p) len_m + b(p) time_s`` of the path found.
        On a generated move set (``pitch_limited``) the path is in voxels, not padded.
        """
        c = self.cfg
        if is_lattice(problem):
            linear = c.schedule == "linear"
            return self._lattice.run(
                problem, a0=c.a, b0=c.b, a1=c.a_end if linear else None, b1=c.b_end if linear else None,
                h_weight=c.heuristic_weight, reduced=c.neighbourhood == "reduced", cone_deg=c.cone_deg,
                penalty_cells=c.restore_penalty_cells, max_expansions=c.max_expansions,
                last_arrival_s=problem.fleet_last_arrival_s if c.fleet_coupled else -np.inf,
                h_now=c.heuristic_weights == "current")
        grid = problem.grid
        uav = problem.uav
        pg = grid.padded
        buf = self.buffers(grid)
        gen = buf.next_gen()
        # The kernel works in cost per cell edge (metres / cell_m, seconds / cell_m): with
        # a = 1, b = 0 its arithmetic is exact A*'s to the bit, so f ties stay ties and
        # the tie-break (deeper first) is not scrambled by rounding of cell_m multiples.
        len_u = MOVE_CELLS.copy()
        time_u = uav.move_times_s(MOVES)  # offsets in cells: seconds / cell_m (the envelope of eq. 8-9)
        split_time = max(uav.ascent_mps, uav.descent_mps) * SQRT2 <= uav.cruise_mps
        linear = c.schedule == "linear"
        a1, b1 = (c.a_end, c.b_end) if linear else (c.a, c.b)
        ds = np.subtract(problem.goal, problem.start)  # signed: the time bound climbs or descends
        c0 = _heuristic(int(ds[0]), int(ds[1]), int(ds[2]), 1.0, float(uav.cruise_mps), float(uav.ascent_mps),
                        float(uav.descent_mps), bool(split_time), min(c.a, a1), min(c.b, b1))
        a_h = min(c.a, a1)
        b_h = min(c.b, b1)
        # one level cell of cost at the cheaper end of the schedule (never 0: a, b never both are)
        penalty = c.restore_penalty_cells * c.heuristic_weight * min(c.a + c.b / uav.cruise_mps,
                                                                     a1 + b1 / uav.cruise_mps)
        code, exp, deferred, cost = _improved_kernel(
            pg.occ, pg.px, pg.py, pg.offsets_u, _DX, _DY, _DZ, MOVE_REQUIRED, pg.block_offsets_u,
            pg.index(problem.start), pg.index(problem.goal), c.max_expansions, buf.g, buf.pmove, buf.state, gen,
            len_u, time_u, 1.0, float(uav.cruise_mps), float(uav.ascent_mps), float(uav.descent_mps),
            bool(split_time), float(c.a), float(c.b), float(a1), float(b1), linear, c0,
            float(c.heuristic_weight), c.neighbourhood == "reduced", math.cos(math.radians(c.cone_deg)), float(penalty),
            c.heuristic_weights == "current",
        )
        path = trace_back(pg.index(problem.goal), buf.pmove, pg.offsets) if code == KernelCode.OK else None
        return code, exp, deferred, cost * grid.cell_m, path

    def plan(self, problem: Problem) -> PlanResult:
        t0 = time.perf_counter()
        err = problem.input_error()
        if err:
            return PlanResult(Status.INVALID_INPUT, message=err)
        code, exp, deferred, cost, ppath = self.search(problem)
        runtime = time.perf_counter() - t0
        detail = f"{exp} expansions ({deferred} deferred full-neighbourhood restores)"
        code = KernelCode(code)
        if code != KernelCode.OK:
            why = (f"goal {problem.goal} is not reachable from {problem.start}" if code == KernelCode.UNREACHABLE
                   else f"expansion budget {self.cfg.max_expansions} exhausted")
            return PlanResult(code.status, iterations=exp, converge_iter=exp, runtime_s=runtime,
                              message=f"{why}; {detail}")
        path = ppath if is_lattice(problem) else problem.grid.padded.unravel(ppath)
        return finish_path(problem, path, iterations=exp, converge_iter=exp, runtime_s=runtime,
                           message=f"eq. 16 cost {cost:.6g}; {detail}")
