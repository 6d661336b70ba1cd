"""Exact A* on MovingAI maps: uavfire's kernel against the A* of two PyPI packages.

Every planner gets the same map and the same queries, and its own grid object built
once per map outside the timing (pathfinding3d's grid of node objects takes about
10 s on Simple.3dmap). Per query, only the search call is timed, in CPU time
(``time.process_time``: the machine is shared, and a process waiting for a core is not
charged), each query ``repeats`` times back to back, the median kept, minus the clock's
own cost (:func:`clock_overhead_s`, measured in the same run and subtracted from every
planner's every timing alike: on the shortest queries ours takes 4-9 us, of which the two
clock reads are about 1 us):

- ours: ``AStar.search(grid, start, goal)``, the wrapper that runs the kernel and
  returns the path (the trace-back included), the same work as the peers' calls (a
  path and its cost); ``AStar.plan`` adds input checks and waypoint times, about
  0.1-0.2 ms a query, which only the shortest queries notice (docs/benchmarks.md);
- pathfinding3d: ``AStarFinder.find_path``; the ``grid.cleanup()`` it needs before
  every search (a pass over every node object) is not timed;
- python-motion-planning: ``AStar.plan()`` of one planner per map whose ``start`` and
  ``goal`` are set per query (its constructor computes a distance transform of the
  whole map, which is not timed either).

Move rules: all three use the 26 (3D) or 8 (2D) unit moves without corner cutting
(every voxel of the box a move spans must be free), which is the rule MovingAI states
its optimal lengths under; the benchmark checks each planner's length against
MovingAI's optimum rather than trusting that reading of their code. Heuristics differ
(ours and pathfinding3d: octile; python-motion-planning: Euclidean), which changes the
expansions, not the lengths.

Only the search call is between the clock reads; the planner's path is turned into a
length after its repeats (for ours the harness's own numpy work, which used to run
between our repeats and cool the caches our next repeat ran in; python-motion-planning
computes its length inside ``plan()``, pathfinding3d's ``cleanup`` must run between its
repeats).

Large maps (``run_map(..., limits=...)``): a peer whose set-up memory, projected from the
bytes per voxel it took on an earlier map of the same run, exceeds the limit is a row
``unavailable`` saying so (pathfinding3d: one Python object per voxel); every query runs
under a CPU-time limit (``setitimer(ITIMER_PROF)``: the peers are pure Python, so the
signal stops them mid-search) and a memory limit (``RLIMIT_AS``: address space beyond
the set-up), and a query that hits one is a ``limit`` row whose ``cpu_s`` is the CPU
time it had used, a lower bound of what it needed.
"""

from __future__ import annotations

import contextlib
import gc
import importlib.metadata
import os
import resource
import signal
import time

import numpy as np

from table import OURS_ASTAR
from uavfire.planners.common import KernelCode

GRID26 = "26/8 unit moves, no corner cutting"


class PeerUnavailable(RuntimeError):
    """The peer package is not installed or does not work here (the message says why)."""


class CpuTimeLimit(Exception):
    """A call ran out of its CPU-time limit (:func:`cpu_limit`)."""


@contextlib.contextmanager
def cpu_limit(seconds: float | None):
    """Raise :class:`CpuTimeLimit` inside the block once it has used ``seconds`` of CPU time.

    ``ITIMER_PROF`` counts the process's user and system time, the clock every timing
    here uses. Python code is interrupted at its next bytecode; a numba kernel only when
    it returns (ours never comes near the limits used).
    """
    if not seconds:
        yield
        return

    def _raise(_sig, _frame):
        raise CpuTimeLimit(f"CPU-time limit of {seconds:g} s reached")

    old = signal.signal(signal.SIGPROF, _raise)
    signal.setitimer(signal.ITIMER_PROF, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, old)


def _vm_bytes() -> int:
    """This process's address space now (``VmSize``; 0 where there is none)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    return 0


@contextlib.contextmanager
def memory_limit(extra_bytes: int | None):
    """Inside the block, allocations beyond ``extra_bytes`` more address space raise ``MemoryError``.

    ``RLIMIT_AS`` (soft) set to the address space now plus ``extra_bytes``, restored after:
    a peer's long search on a large map (a pure-Python search keeps an object per node it
    generates) stops with ``MemoryError`` instead of swapping the shared machine.
    """
    now = _vm_bytes()
    if not extra_bytes or not now:
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = now + int(extra_bytes)
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
        gc.collect()


def clock_overhead_s(n: int = 20_000) -> float:
    """The shortest interval two back-to-back ``time.process_time()`` calls measure (median of ``n``).

    Every timing here is ``t = process_time(); call(); process_time() - t``, so this much of
    each is the clock itself, not the planner; it is subtracted from every planner's times.
    """
    pt = time.process_time
    d = []
    for _ in range(n):
        t = pt()
        d.append(pt() - t)
    return float(np.median(d))


def rss_bytes() -> int:
    """Resident memory of this process now (``/proc/self/statm``; 0 where there is none)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * (os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, IndexError):
        return 0


def available_bytes() -> int:
    """``MemAvailable`` of ``/proc/meminfo`` (0 where there is none)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError):
        pass
    return 0


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def polyline_cells(points) -> float:
    """Length in cells of a path of voxel coordinates."""
    p = np.asarray(points, np.float64)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


class Peer:
    """What every planner here provides: ``prepare(grid)``, ``search(start, goal)`` -> ``(cpu_s, raw)``,
    ``result(raw)`` -> ``(length_cells or None, expansions, message)``, ``release()``."""

    def release(self) -> None:
        """Drop the map's objects (pathfinding3d's node grid is gigabytes on a large map)."""
        for k in ("grid", "finder", "planner", "map"):
            self.__dict__.pop(k, None)


class Ours(Peer):
    """uavfire's exact A* (``uavfire.planners.astar``, grid26)."""

    name = OURS_ASTAR
    move_rule = GRID26

    def prepare(self, grid) -> None:
        from uavfire.planners.astar import AStar

        self.grid = grid
        self.planner = AStar()

    def search(self, start, goal):
        """``(cpu_s, raw result)``: only the search call is timed."""
        t = time.process_time()
        res = self.planner.search(self.grid, start, goal)
        return time.process_time() - t, res

    def result(self, res):
        """``(length_cells or None, expansions, message)`` of a raw result."""
        code, exp, _cost, ppath = res
        if ppath is None:
            return None, exp, f"kernel code {KernelCode(code).name}"
        return polyline_cells(self.grid.padded.unravel(ppath)), exp, ""


class PathFinding3D(Peer):
    """pathfinding3d's ``AStarFinder`` with ``DiagonalMovement.only_when_no_obstacle``."""

    def __init__(self):
        self.name = f"pathfinding3d {_version('pathfinding3d')}"
        self.move_rule = GRID26 + " (only_when_no_obstacle)"

    def prepare(self, grid) -> None:
        try:
            from pathfinding3d.core.diagonal_movement import DiagonalMovement
            from pathfinding3d.core.grid import Grid
            from pathfinding3d.finder.a_star import AStarFinder
        except Exception as exc:  # noqa: BLE001 - any import failure is reported, not raised
            raise PeerUnavailable(f"pathfinding3d does not import: {exc!r}") from None
        # its matrix is indexed [x][y][z]; a value >= 1 is walkable (the weight)
        walk = np.ascontiguousarray((grid.occ == 0).astype(np.int64).transpose(2, 1, 0))
        self.grid = Grid(matrix=walk.tolist())
        self.finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)

    def search(self, start, goal):
        self.grid.cleanup()  # node state of the last search (not timed)
        s, g = self.grid.node(*start), self.grid.node(*goal)
        t = time.process_time()
        res = self.finder.find_path(s, g, self.grid)
        return time.process_time() - t, res

    def result(self, res):
        path, runs = res
        if not path:
            return None, runs, "find_path returned no path"
        return polyline_cells([(n.x, n.y, n.z) for n in path]), runs, ""


class PythonMotionPlanning(Peer):
    """python-motion-planning's ``AStar`` on its ``Grid`` (``strict_collision=True``)."""

    def __init__(self):
        self.name = f"python-motion-planning {_version('python-motion-planning')}"
        self.move_rule = GRID26 + " (strict_collision)"

    def prepare(self, grid) -> None:
        try:
            from python_motion_planning.common import TYPES, Grid
            from python_motion_planning.path_planner import AStar
        except Exception as exc:  # noqa: BLE001
            raise PeerUnavailable(f"python-motion-planning does not import: {exc!r}") from None
        # its type map is indexed [x, y(, z)]; a 2D map (one layer) becomes a 2D grid
        occ = grid.occ[0] if grid.nz == 1 else grid.occ
        tm = np.ascontiguousarray(np.where(occ != 0, TYPES.OBSTACLE, TYPES.FREE).astype(np.int8).T)
        self.dim = tm.ndim
        bounds = [[0, n] for n in tm.shape]
        self.map = Grid(bounds=bounds, resolution=1.0, type_map=tm, strict_collision=True)
        origin = tuple([0] * self.dim)
        self.planner = AStar(map_=self.map, start=origin, goal=origin)  # its distance transform, once

    def search(self, start, goal):
        self.planner.start = tuple(int(c) for c in start[: self.dim])
        self.planner.goal = tuple(int(c) for c in goal[: self.dim])
        t = time.process_time()
        res = self.planner.plan()
        return time.process_time() - t, res

    def result(self, res):
        _path, info = res
        if not info["success"]:
            return None, len(info["expand"]), "plan() reported success False"
        return float(info["length"]), len(info["expand"]), ""


#: Short queries are repeated until this much CPU time (and at least ``repeats`` runs) ...
MIN_TOTAL_S = 0.002
#: ... but at most this many runs.
MAX_REPEATS = 50


def peers() -> list:
    return [Ours(), PathFinding3D(), PythonMotionPlanning()]


def pick_queries(scen, n: int) -> list:
    """``n`` scenarios at evenly spaced ranks of the optimal length (shortest to longest)."""
    order = sorted(range(len(scen)), key=lambda i: (scen[i].optimal, i))
    if n >= len(order):
        return [scen[i] for i in order]
    return [scen[order[int(k)]] for k in np.linspace(0, len(order) - 1, n).round()]


def run_map(label: str, grid, queries, planners, repeats: int, log=print, clock_s: float = 0.0,
            limits: dict | None = None) -> list[dict]:
    """Rows (``table.ASTAR_KEYS``) of every planner on every query of one map.

    ``clock_s`` (:func:`clock_overhead_s`) is subtracted from every timing. ``limits``
    (large maps): ``cpu_s``, the CPU-time limit of one query, and ``setup_bytes`` with
    ``bytes_per_voxel`` (planner name -> set-up bytes per voxel measured on an earlier map):
    a planner whose projected set-up exceeds ``setup_bytes`` is not set up. The set-up
    bytes per voxel measured here are added to ``bytes_per_voxel``.
    """
    limits = {} if limits is None else limits  # the caller's dict: it collects bytes_per_voxel
    per_voxel = limits.setdefault("bytes_per_voxel", {})
    cap = limits.get("cpu_s")
    rows = []
    nan = float("nan")
    for p in planners:
        base = {"map": label, "voxels": int(grid.occ.size), "planner": p.name, "move_rule": p.move_rule}
        unavailable = {**base, "query": -1, "status": "unavailable", "length_cells": nan, "optimal_cells": nan,
                       "expansions": 0, "cpu_s": 0.0}
        bpv = per_voxel.get(p.name)
        if limits.get("setup_bytes") and bpv and bpv * grid.occ.size > limits["setup_bytes"]:
            msg = (f"set-up would need about {bpv * grid.occ.size / 2**30:,.1f} GiB ({bpv:,.0f} bytes a voxel, "
                   f"measured on an earlier map of this run) > the limit {limits['setup_bytes'] / 2**30:,.1f} GiB "
                   "(half the memory available at the start)")
            log(f"  {p.name}: not run: {msg}")
            rows.append({**unavailable, "message": msg})
            continue
        t0 = time.perf_counter()
        rss0 = rss_bytes()
        try:
            with cpu_limit(limits.get("setup_cpu_s")):
                p.prepare(grid)
                # warm-up: compile / load; start = goal, so on a large map it costs no search
                p.search(queries[0].start, queries[0].start)
        except PeerUnavailable as exc:
            log(f"  {p.name}: {exc}")
            rows.append({**unavailable, "message": str(exc)})
            continue
        except CpuTimeLimit:
            msg = f"set-up and the first query took more than {limits['setup_cpu_s']:g} s of CPU time"
            log(f"  {p.name}: not run: {msg}")
            rows.append({**unavailable, "message": msg})
            continue
        except Exception as exc:  # noqa: BLE001 - a peer that breaks on set-up is reported as such
            msg = f"set-up failed: {exc!r}"
            log(f"  {p.name}: {msg}")
            rows.append({**unavailable, "message": msg})
            continue
        per_voxel.setdefault(p.name, max(rss_bytes() - rss0, 0) / grid.occ.size)
        log(f"  {p.name}: set up in {time.perf_counter() - t0:.1f} s, "
            f"{(rss_bytes() - rss0) / 2**20:,.0f} MiB more resident memory")
        for s in queries:
            row = {**base, "query": s.index, "optimal_cells": float(s.optimal)}
            times, res = [], None
            t_query = time.process_time()
            try:
                # the same rule for every planner: at least ``repeats`` runs and, for short
                # calls, until MIN_TOTAL_S of CPU time (at most MAX_REPEATS runs): a median of 3
                # runs of a 5 us call is at the mercy of one preemption on a loaded machine
                while len(times) < repeats or (sum(times) < MIN_TOTAL_S and len(times) < MAX_REPEATS):
                    with memory_limit(limits.get("query_bytes")), cpu_limit(cap):
                        dt, res = p.search(s.start, s.goal)
                    times.append(max(dt - clock_s, 0.0))
                    if cap:  # large map: one run (a peer's query takes up to the limit)
                        break
                length, exp, msg = p.result(res)
            except (CpuTimeLimit, MemoryError) as exc:
                used = time.process_time() - t_query
                res = None
                why = (str(exc) if isinstance(exc, CpuTimeLimit) else
                       f"memory limit of {limits.get('query_bytes', 0) / 2**30:.1f} GiB more address space reached")
                rows.append({**row, "status": "limit", "message": f"{why} after {used:.1f} s of CPU time",
                             "length_cells": nan, "expansions": 0, "cpu_s": used})
                log(f"  {p.name}: query {s.index} stopped: {why} after {used:.1f} s of CPU time")
                continue
            except Exception as exc:  # noqa: BLE001 - recorded as a row, never a crash
                rows.append({**row, "status": "error", "message": repr(exc), "length_cells": nan,
                             "expansions": 0, "cpu_s": nan})
                continue
            rows.append({**row, "status": "ok" if length is not None else "no_path", "message": msg,
                         "length_cells": nan if length is None else float(length),
                         "expansions": int(exp), "cpu_s": float(np.median(times))})
        done = [r for r in rows if r["planner"] == p.name and r["status"] == "ok"]
        log(f"  {p.name}: {len(done)}/{len(queries)} solved, {sum(r['cpu_s'] for r in done):.3f} s CPU")
        p.release()
    return rows
