"""Artificial potential field (APF) on the voxel grid, with a basin-filling escape.

The potential of voxel ``v`` (metres of attraction) is

    U(v) = k_att d(v, goal) + 0.5 k_rep (1 / rho(v) - 1 / rho0)^2  [rho(v) < rho0]  + W(v),

with ``d`` the straight-line distance to the goal (m), ``rho`` the distance from the
voxel centre to the nearest blocked voxel centre (m; exact up to ``rho0``, computed
lazily per visited voxel and cached per grid, the grid's faces counting as blocked
so they repel too) and ``W`` the
learned raise of the escape (below). A step moves to the legal move with the lowest
``U``: a steepest-descent step of the discrete field. The moves are the problem's
motion model (:mod:`uavfire.motion`): on ``pitch_limited`` the generated moves whose
pitch is within eq. 13's limit, legal when the segment's supercover is free, vertical
ones only in the take-off column (up to ``Problem.takeoff_top_z``) and the goal's
column, so the climb rate is within the limit by construction; without a motion
model (``Problem.motion`` None, MovingAI maps) the 26 unit moves, no corner cutting.

Local minimum: when no neighbour is lower than the current voxel, the current voxel
is raised to ``min U(neighbour) + delta`` (``delta = raise_cells`` cells of attraction)
and the walk moves to that lowest neighbour. Raised voxels act as virtual obstacles
and fill the basin until the walk spills out of it (the learning rule of LRTA*,
which reaches the goal in a finite connected grid). An oscillation is a move into a
voxel visited before; both counts are reported. The walk ends at the goal, or when
the iteration, escape or time budget is exhausted (status ``timeout``); a goal in
another face-connected component is ``unreachable`` before any step. The delivered
path is the walk with its loops cut out.
"""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass

import numpy as np

from uavfire._numba import njit
from uavfire.errors import check_int, check_range
from uavfire.grid import MOVE_CELLS, MOVE_REQUIRED, VoxelGrid
from uavfire.planners.common import ANYTIME_TIME_BUDGET_S
from uavfire.planners.common import (KernelCode, StampedBuffers, buffers_for, config_or_kwargs, connected,
                                     converge_iteration)
from uavfire.planners.lattice import LatticeTables
from uavfire.problem import PlanResult, Problem, Status, finish_path

#: the 26 unit moves as one-word masks and no vertical exemption (``problem.motion`` None)
_GRID26_REQ = np.ascontiguousarray(MOVE_REQUIRED.astype(np.uint64).reshape(-1, 1))
_GRID26_VERT = np.zeros(len(MOVE_CELLS), np.bool_)

_FIELDS: "weakref.WeakKeyDictionary[VoxelGrid, dict]" = weakref.WeakKeyDictionary()


def distance_field_cells(grid: VoxelGrid, pad: int = 1) -> np.ndarray:
    """Flat padded float32 cache of the truncated obstacle distance (cells), filled lazily.

    Indexed like ``grid.padded_by(pad)`` (one cache per border width: the
    pitch-limited move set needs a border as wide as its reach).

    Entries start at -1 (unknown); the kernel fills an entry the first time the
    walk evaluates that voxel (:func:`_rho_cells`), and the cache stays valid for
    every later query on the same grid. A full Euclidean distance transform of a
    100-million-voxel city took 30 s; a walk evaluates a few thousand voxels.
    """
    per_pad = _FIELDS.setdefault(grid, {})
    f = per_pad.get(pad)
    if f is None:
        f = np.full(grid.padded_by(pad).occ.size, -1.0, dtype=np.float32)
        per_pad[pad] = f
    return f


@njit
def _rho_cells(v, occ, px, py, pz, reach, dist):
    """Distance (cells) from voxel ``v``'s centre to the nearest blocked voxel centre, capped.

    Returns ``min(true distance, reach + 1)``: a blocked centre outside the
    ``(2 reach + 1)^3`` box around ``v`` is at least ``reach + 1`` cells away, and
    ``reach + 1`` cells is beyond the repulsion's influence. Outside the padded array counts as blocked, as its
    border does. Cached in ``dist``.
    """
    d = dist[v]
    if d >= 0.0:
        return d
    x = v % px
    y = (v // px) % py
    z = v // (px * py)
    best2 = (reach + 1) * (reach + 1)
    for dz in range(-reach, reach + 1):
        for dy in range(-reach, reach + 1):
            for dx in range(-reach, reach + 1):
                r2 = dx * dx + dy * dy + dz * dz
                if r2 >= best2:
                    continue
                cx = x + dx
                cy = y + dy
                cz = z + dz
                if cx < 0 or cy < 0 or cz < 0 or cx >= px or cy >= py or cz >= pz:
                    best2 = r2
                elif occ[cx + px * (cy + py * cz)] != 0:
                    best2 = r2
    d = np.float32(math.sqrt(best2))
    dist[v] = d
    return d


@njit
def _fill_field(occ, px, py, pz, reach, dist):
    for v in range(occ.shape[0]):
        _rho_cells(v, occ, px, py, pz, reach, dist)


def truncated_distance_cells(grid: VoxelGrid, reach: int) -> np.ndarray:
    """The whole truncated distance field (padded, flat) at once: for tests and pictures."""
    pg = grid.padded
    dist = np.full(pg.occ.size, -1.0, dtype=np.float32)
    _fill_field(pg.occ, pg.px, pg.py, pg.pz, int(reach), dist)
    return dist


@njit
def _potential(v, occ, px, py, pz, reach, gx, gy, gz, cell_m, k_att, k_rep, rho0_m, dist, learned, stamp, gen):
    """``U(v)`` (see the module docstring)."""
    pxy = px * py
    ex = np.float64(v % px) - gx
    ey = np.float64((v // px) % py) - gy
    ez = np.float64(v // pxy) - gz
    u = k_att * cell_m * math.sqrt(ex * ex + ey * ey + ez * ez)
    rho = np.float64(_rho_cells(v, occ, px, py, pz, reach, dist)) * cell_m
    if rho < rho0_m:
        q = 1.0 / rho - 1.0 / rho0_m
        u += 0.5 * k_rep * q * q
    if stamp[v] == gen:  # visited in this query: its learned raise is valid
        u += learned[v]
    return u


@njit
def _apf_chunk(occ, px, py, pz, reach, offsets, req, block_off, vert, vert_anywhere, take_top_z, s, t, gx, gy, gz,
               cell_m, k_att, k_rep, rho0_m, raise_u, dist, learned, stamp, gen, walk, trace, meta, walk_m, step_m,
               it_end, max_escapes):
    """Walk until the goal, iteration ``it_end`` or ``max_escapes`` local minima.

    A step chooses among the moves of the motion model (:mod:`uavfire.motion`):
    ``offsets`` their padded flat offsets, ``req[m]`` the block bits (words of 64)
    the segment of move ``m`` sweeps, ``block_off`` the padded offset of each block
    bit. ``vert[m]`` flags pure vertical moves, legal only in the start's column up
    to padded layer ``take_top_z`` and anywhere in the goal's column, unless
    ``vert_anywhere``. Every step is thus a legal move of the set: on the
    pitch-limited set its climb rate is within eq. 13's limit by construction.

    ``meta = [iteration, walk_len, escapes, oscillations]``; ``walk`` holds padded
    indices, ``walk_m[0]`` the walked length (m). ``trace[it]`` is the walked length
    plus the straight-line distance left (m) after iteration ``it``.

    Returns
    -------
    KernelCode
        OK (goal reached), RUNNING (iteration limit of this chunk) or BUDGET
        (escape budget exhausted, or boxed in).
    """
    it = meta[0]
    n = meta[1]
    esc = meta[2]
    osc = meta[3]
    nm = offsets.shape[0]
    nw = req.shape[1]
    nb = block_off.shape[0]
    pxu = np.uint64(px)
    pyu = np.uint64(py)
    su = np.uint64(s)
    sx = su % pxu
    sy = (su // pxu) % pyu
    tu = np.uint64(t)
    tx = tu % pxu
    ty = (tu // pxu) % pyu
    blocked = np.zeros(nw, np.uint64)
    one = np.uint64(1)
    u = np.uint64(walk[n - 1])
    while it < it_end:
        if u == tu:
            break
        for w in range(nw):
            blocked[w] = 0
        for b in range(nb):
            if occ[u + block_off[b]] != 0:
                blocked[b >> 6] |= one << np.uint64(b & 63)
        ux = u % pxu
        uy = (u // pxu) % pyu
        uz = np.int64(u // (pxu * pyu))
        in_start_col = ux == sx and uy == sy
        in_goal_col = ux == tx and uy == ty
        best = -1
        bu = np.inf
        for m in range(nm):
            if vert[m] and not vert_anywhere:
                v = np.int64(u + offsets[m])
                vz = v // (px * py)
                if not (in_goal_col or (in_start_col and max(uz, vz) <= take_top_z)):
                    continue
            bad = False
            for w in range(nw):
                if blocked[w] & req[m, w]:
                    bad = True
                    break
            if bad:
                continue
            pu = _potential(np.int64(u + offsets[m]), occ, px, py, pz, reach, gx, gy, gz, cell_m, k_att, k_rep, rho0_m,
                            dist, learned, stamp, gen)
            if pu < bu:
                bu = pu
                best = m
        if best < 0:  # boxed in: no legal move at all
            meta[0] = it
            meta[2] = max_escapes + 1
            return KernelCode.BUDGET
        here = _potential(np.int64(u), occ, px, py, pz, reach, gx, gy, gz, cell_m, k_att, k_rep, rho0_m, dist, learned,
                          stamp, gen)
        if bu >= here:
            # local minimum (or plateau): raise this voxel above its lowest neighbour
            esc += 1
            if esc > max_escapes:
                meta[0] = it
                meta[1] = n
                meta[2] = esc
                meta[3] = osc
                return KernelCode.BUDGET
            learned[u] += bu + raise_u - here  # u is visited, so its entry is live
        u = u + offsets[best]
        if stamp[u] == gen:
            osc += 1
        else:
            stamp[u] = gen
            learned[u] = 0.0
        walk[n] = np.int64(u)
        n += 1
        walk_m[0] += step_m[best]
        ex = np.float64(u % pxu) - gx
        ey = np.float64((u // pxu) % pyu) - gy
        ez = np.float64(u // (pxu * pyu)) - gz
        trace[it] = walk_m[0] + cell_m * math.sqrt(ex * ex + ey * ey + ez * ez)
        it += 1
    meta[0] = it
    meta[1] = n
    meta[2] = esc
    meta[3] = osc
    return KernelCode.OK if u == tu else KernelCode.RUNNING


@njit
def _cut_loops(walk):
    """The walk with every loop removed (a voxel's first visit is kept, later ones cut back)."""
    first = dict()
    out = np.empty(walk.shape[0], np.int64)
    n = 0
    for i in range(walk.shape[0]):
        v = walk[i]
        if v in first:
            k = first[v]
            for j in range(k + 1, n):
                del first[out[j]]
            n = k + 1
        else:
            first[v] = n
            out[n] = v
            n += 1
    return out[:n]


def apf_buffers(grid: VoxelGrid) -> StampedBuffers:
    """APF buffers (8 bytes per voxel): ``state == gen`` marks a voxel visited in this
    query; ``learned`` (its raise, float32) is valid only then and is zeroed on the first visit."""
    return StampedBuffers(grid, 1, learned=np.float32)


def apf_buffers_padded(grid: VoxelGrid, pad: int) -> StampedBuffers:
    """:func:`apf_buffers` on ``grid.padded_by(pad)`` (a move set's border)."""
    return StampedBuffers(grid, 1, pad=pad, learned=np.float32)


@dataclass
class APFConfig:
    """``conf/planner/apf.yaml`` (see ``docs/planners.md``)."""

    name: str = "apf"
    #: attraction gain k_att (potential per metre of distance to the goal)
    attract_gain: float = 1.0
    #: repulsion gain k_rep (potential x m^2)
    repulse_gain: float = 500.0
    #: repulsion influence distance rho0 (m)
    influence_m: float = 10.0
    #: raise of a local minimum above its lowest neighbour, in cells of attraction
    raise_cells: float = 1.0
    #: iteration (step) budget
    max_iterations: int = 1_000_000
    #: local-minimum escape budget
    max_escapes: int = 200_000
    #: wall-clock budget per query (s), read between kernel chunks; the anytime planners' shared default
    time_budget_s: float = ANYTIME_TIME_BUDGET_S

    def __post_init__(self):
        check_range("planner.attract_gain", self.attract_gain, 0.0, 1e6, lo_open=True)
        check_range("planner.repulse_gain", self.repulse_gain, 0.0, 1e9)
        check_range("planner.influence_m", self.influence_m, 0.0, 1000.0, lo_open=True)
        check_range("planner.raise_cells", self.raise_cells, 0.0, 1e6, lo_open=True)
        check_range("planner.time_budget_s", self.time_budget_s, 0.0, 3600.0, lo_open=True)
        check_int("planner.max_iterations", self.max_iterations, 1, 10**9)
        check_int("planner.max_escapes", self.max_escapes, 0, 10**9)


class APF:
    """APF planner: steepest descent on ``U`` with basin filling (see the module docstring).

    Parameters
    ----------
    cfg : APFConfig, optional
        Gains, escape and budgets; keyword arguments build one.
    """

    name = "apf"
    #: steps per kernel call between wall-clock checks
    chunk = 65536

    def __init__(self, cfg: APFConfig | None = None, **kw):
        self.cfg = config_or_kwargs(APFConfig, cfg, kw)
        self._buf: StampedBuffers | None = None
        self._lattice: LatticeTables | None = None

    @classmethod
    def from_config(cls, cfg: APFConfig) -> "APF":
        return cls(cfg)

    def buffers(self, grid: VoxelGrid, pad: int = 1) -> StampedBuffers:
        if pad == 1:
            self._buf = buffers_for(self._buf if self._buf is None or self._buf.pad == 1 else None, grid, apf_buffers)
        elif self._buf is None or self._buf.grid is not grid or self._buf.pad != pad:
            self._buf = None  # drop the old buffers before allocating new ones
            self._buf = apf_buffers_padded(grid, pad)
        return self._buf

    def prepare(self, grid: VoxelGrid) -> None:
        """Build the per-grid caches (distance cache, components, buffers) outside any timing."""
        distance_field_cells(grid)
        connected(grid, (0, 0, 0), (0, 0, 0))
        self.buffers(grid)

    def tables(self, problem: Problem):
        """``(padded grid, offsets, req words, block offsets, vertical flags, anywhere, step cells)``.

        ``problem.motion`` None: the 26 unit moves (no corner cutting); otherwise the
        problem's move set, whose segments' supercovers give the required bits.
        """
        grid, ms = problem.grid, problem.motion
        if ms is None:
            pg = grid.padded
            return (pg, pg.offsets_u, _GRID26_REQ, pg.block_offsets_u, _GRID26_VERT, True, MOVE_CELLS)
        lt = self._lattice
        if lt is None or lt.grid is not grid or lt.ms is not ms:
            self._lattice = None  # drop the old tables before building new ones
            lt = self._lattice = LatticeTables(grid, ms)
        return (lt.pg, lt.offsets_u, lt.req, lt.block_off_u, lt.vert, bool(ms.vertical_anywhere), ms.cells)

    def plan(self, problem: Problem) -> PlanResult:
        c = self.cfg
        t0 = time.perf_counter()
        err = problem.input_error()
        if err:
            return PlanResult(Status.INVALID_INPUT, message=err)
        grid = problem.grid
        if not connected(grid, problem.start, problem.goal):
            return PlanResult(Status.UNREACHABLE, runtime_s=time.perf_counter() - t0,
                              message=f"goal {problem.goal} is not face-connected to start {problem.start}")
        pg, offsets, req, block_off, vert, anywhere, step_cells = self.tables(problem)
        dist = distance_field_cells(grid, pg.pad)
        reach = int(math.ceil(c.influence_m / grid.cell_m))  # cells the repulsion can see
        buf = self.buffers(grid, pg.pad)
        gen = buf.next_gen()
        s = pg.index(problem.start)
        t = pg.index(problem.goal)
        gx, gy, gz = (float(v + pg.pad) for v in problem.goal)  # padded coordinates
        walk = np.empty(c.max_iterations + 1, np.int64)
        walk[0] = s
        buf.state[s] = gen
        buf.learned[s] = 0.0
        trace = np.empty(c.max_iterations)
        meta = np.array([0, 1, 0, 0], np.int64)
        walk_m = np.zeros(1)
        step_m = step_cells * grid.cell_m
        top = (pg.pz - 1) if problem.takeoff_top_z is None else int(problem.takeoff_top_z) + pg.pad
        code = KernelCode.RUNNING
        timed_out = False
        while code == KernelCode.RUNNING and meta[0] < c.max_iterations:
            end = min(int(meta[0]) + self.chunk, c.max_iterations)
            code = _apf_chunk(pg.occ, pg.px, pg.py, pg.pz, reach, offsets, req, block_off, vert, anywhere, top, s, t,
                              gx, gy, gz,
                              float(grid.cell_m), float(c.attract_gain), float(c.repulse_gain), float(c.influence_m),
                              float(c.raise_cells * c.attract_gain * grid.cell_m), dist, buf.learned, buf.state,
                              gen, walk, trace, meta, walk_m, step_m, end, c.max_escapes)
            if code == KernelCode.RUNNING and time.perf_counter() - t0 >= c.time_budget_s:
                timed_out = True
                break
        it, n, esc, osc = (int(v) for v in meta)
        trace = trace[:it].copy()
        detail = f"{it} steps, {esc} local-minimum escapes, {osc} oscillations (revisits)"
        if code != KernelCode.OK:
            if timed_out:
                why = f"time budget {c.time_budget_s} s"
            elif code == KernelCode.BUDGET:
                why = f"escape budget {c.max_escapes}"
            else:
                why = f"iteration budget {c.max_iterations}"
            return PlanResult(code.status, iterations=it, converge_iter=converge_iteration(trace), trace=trace,
                              runtime_s=time.perf_counter() - t0,
                              message=f"goal not reached within the {why} (APF is incomplete); {detail}")
        path = pg.unravel(_cut_loops(walk[:n]))
        runtime = time.perf_counter() - t0
        return finish_path(problem, path, iterations=it, converge_iter=converge_iteration(trace), trace=trace,
                           runtime_s=runtime, message=detail)
