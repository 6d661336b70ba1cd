"""What the planners share: kernel status codes, stamped buffers, trace-back, heuristics.

Everything a planner module (and the SIPP search of :mod:`uavfire.fleet.sipp`)
needs beyond its own algorithm lives here once:

- :class:`KernelCode`, the codes a kernel returns, and their :class:`~uavfire.problem.Status`;
- :class:`StampedBuffers`, per-voxel arrays reused across queries on one grid;
- :func:`trace_back`, the path from the move each voxel was reached by;
- :func:`octile_cells`, the 3D octile distance (the consistent heuristic of the
  26-connected grid);
- :func:`connected` (face-connected components) and :func:`converge_iteration`;
- :func:`config_or_kwargs`, the one way a planner is built from its config.
"""

from __future__ import annotations

import enum
import weakref

import numpy as np

from uavfire._numba import njit
from uavfire.grid import SQRT2, SQRT3, VoxelGrid
from uavfire.problem import Status
from uavfire.planners.configs import ANYTIME_TIME_BUDGET_S  # noqa: F401 - re-exported


class KernelCode(enum.IntEnum):
    """What a search kernel returns (numba passes the members in and out as they are)."""

    #: the goal was reached
    OK = 0
    #: the search space is exhausted without reaching the goal
    UNREACHABLE = 1
    #: an expansion, iteration or escape budget ran out
    BUDGET = 2
    #: a chunked kernel stopped at its chunk's end; the caller calls it again
    RUNNING = 3

    @property
    def status(self) -> Status:
        """The query's outcome when the search ends with this code.

        ``RUNNING`` as a final code means the caller's wall-clock budget stopped it:
        a timeout, like an exhausted budget.
        """
        return _STATUS[self]


_STATUS = {
    KernelCode.OK: Status.OK,
    KernelCode.UNREACHABLE: Status.UNREACHABLE,
    KernelCode.BUDGET: Status.TIMEOUT,
    KernelCode.RUNNING: Status.TIMEOUT,
}


class StampedBuffers:
    """Per-voxel arrays for one grid, reused across queries, reset by a generation stamp.

    A query calls :meth:`next_gen` instead of clearing anything: O(1) set-up. The
    ``state`` array (uint32) holds ``states_per_gen * gen + k`` for the ``k``-th
    state of voxel in this query (a kernel documents its states); any other value
    means "not seen in this query", so the other arrays' entries are then stale.

    An array only some queries need (the fleet-coupled flight time of the lattice
    search) is allocated on first use by :meth:`lazy`.

    Parameters
    ----------
    grid : VoxelGrid
        Arrays cover its padded grid (``grid.padded_by(pad).occ.size`` entries).
    states_per_gen : int
        Stamp values one query uses (1: visited; 2: open, closed; ...).
    pad : int
        Border width of the padded grid the arrays index (a move set's reach).
    **fields : dtype
        The other per-voxel arrays, as attributes of the same name (uninitialised:
        an entry is valid only where ``state`` holds this query's stamp).

    Notes
    -----
    Nothing is filled: ``state`` is zero-allocated (``calloc``: the kernel maps zero
    pages on first touch) and the other arrays are allocated uninitialised, which is
    safe because a kernel reads an entry only where ``state`` says it was written in
    this query (each kernel documents that rule). So a job's resident memory is the
    part of the grid its searches touched, not 13 bytes for every voxel of a 100 M
    voxel city (issue 12: <= 1 GB per large-city job), and the first query into a
    region pays its page faults once (measured in docs/benchmarks.md).
    """

    def __init__(self, grid: VoxelGrid, states_per_gen: int, pad: int = 1, **fields):
        self.grid = grid
        self.states_per_gen = int(states_per_gen)
        self.pad = int(pad)
        n = grid.padded_by(self.pad).occ.size
        self.state = np.zeros(n, np.uint32)
        for name, dtype in fields.items():
            setattr(self, name, np.empty(n, dtype))
        self.gen = 0

    def lazy(self, name: str, dtype) -> np.ndarray:
        """The per-voxel array ``name``, allocated (uninitialised, as the others) on first use."""
        arr = getattr(self, name, None)
        if arr is None:
            arr = np.empty(self.state.size, dtype)
            setattr(self, name, arr)
        return arr

    def next_gen(self) -> int:
        """This query's generation (stamps restart from zero before they would wrap)."""
        self.gen += 1
        if self.states_per_gen * (self.gen + 1) - 1 >= 2**32 - 1:
            self.state[:] = 0
            self.gen = 1
        return self.gen


def buffers_for(current: StampedBuffers | None, grid: VoxelGrid, make) -> StampedBuffers:
    """``current`` if it covers ``grid``, else ``make(grid)`` (a planner keeps one grid's buffers)."""
    if current is None or current.grid is not grid:
        return make(grid)
    return current


@njit
def trace_back(t, pmove, offsets):
    """Padded indices from the start to ``t``, following the move each voxel was reached by.

    ``pmove[v]`` is the move (an index into ``offsets``) that reached ``v``; the
    start holds 255.
    """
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


@njit
def octile_cells(ax, ay, az):
    """3D octile distance in cells between voxels ``|dx|, |dy|, |dz|`` apart.

    The length of the shortest obstacle-free 26-connected path (moves of 1, sqrt 2,
    sqrt 3 cells), hence a consistent heuristic for path length (eq. 6).
    """
    if ax < ay:
        ax, ay = ay, ax
    if ay < az:
        ay, az = az, ay
    if ax < ay:
        ax, ay = ay, ax
    # ax >= ay >= az: az sqrt3-steps, (ay-az) sqrt2-steps, (ax-ay) axis steps
    return ax + (SQRT2 - 1.0) * ay + (SQRT3 - SQRT2) * az


_COMPONENTS: "weakref.WeakKeyDictionary[VoxelGrid, np.ndarray]" = weakref.WeakKeyDictionary()


def free_components(grid: VoxelGrid) -> np.ndarray:
    """Labels of the face-connected components of free voxels, cached per grid.

    Under the no-corner-cutting rule a diagonal move needs its whole box free, so
    two voxels are joined by legal 26-moves exactly when they are face-connected:
    different labels prove a goal unreachable for every planner.
    """
    lab = _COMPONENTS.get(grid)
    if lab is None:
        from scipy import ndimage  # off the import path of a run's first plan (the cold start)

        lab, _ = ndimage.label(grid.occ == 0)
        _COMPONENTS[grid] = lab
    return lab


def connected(grid: VoxelGrid, a, b) -> bool:
    """Whether free voxels ``a`` and ``b`` are joined by legal moves."""
    lab = free_components(grid)
    return lab[a[2], a[1], a[0]] == lab[b[2], b[1], b[0]]


def converge_iteration(trace: np.ndarray, rel: float = 1e-3) -> int:
    """First iteration after which the trace stays within ``rel`` of its final value.

    Returns ``len(trace)`` when the final value is not finite (no solution).
    """
    trace = np.asarray(trace, dtype=np.float64)
    if trace.size == 0 or not np.isfinite(trace[-1]):
        return int(trace.size)
    final = trace[-1]
    off = ~(np.abs(trace - final) <= rel * abs(final))
    idx = np.nonzero(off)[0]
    return int(idx[-1] + 1) if idx.size else 0


def config_or_kwargs(config_cls, cfg, kw: dict):
    """A planner's config: ``cfg`` as given, or one built from keyword arguments.

    Every planner is built as ``Planner(cfg)``, ``Planner(**kw)`` or
    ``Planner.from_config(cfg)``; the config's ``__post_init__`` checks the values.
    """
    if cfg is not None and kw:
        raise TypeError("pass either a config or keyword arguments, not both")
    return cfg if cfg is not None else config_cls(**kw)


