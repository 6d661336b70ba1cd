"""Exact A* on MovingAI maps: uavfire's kernel against the A* of two PyPI packages.

Every planner gets the same map and the same queries, and its own grid object built
once per map outside the timing (pathfinding3d's grid of node objects takes about
10 s on Simple.3dmap). Per query, only the search call is timed, in CPU time
(``time.process_time``: the machine is shared, and a process waiting for a core is not
charged), each query ``repeats`` times, the median kept:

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
"""

from __future__ import annotations

import importlib.metadata
import time

import numpy as np

from table import OURS_ASTAR

GRID26 = "26/8 unit moves, no corner cutting"


class PeerUnavailable(RuntimeError):
    """The peer package is not installed or does not work here (the message says why)."""


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def polyline_cells(points) -> float:
    """Length in cells of a path of voxel coordinates."""
    p = np.asarray(points, np.float64)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


class Ours:
    """uavfire's exact A* (``uavfire.planners.astar``, grid26)."""

    name = OURS_ASTAR
    move_rule = GRID26

    def prepare(self, grid) -> None:
        from uavfire.planners.astar import AStar

        self.grid = grid
        self.planner = AStar()

    def solve(self, start, goal):
        """``(length_cells or None, expansions, cpu_s, message)``."""
        t = time.process_time()
        code, exp, _cost, ppath = self.planner.search(self.grid, start, goal)
        dt = time.process_time() - t
        if ppath is None:
            return None, exp, dt, f"kernel code {code}"
        return polyline_cells(self.grid.padded.unravel(ppath)), exp, dt, ""


class PathFinding3D:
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

    def solve(self, start, goal):
        self.grid.cleanup()  # node state of the last search (not timed)
        s, g = self.grid.node(*start), self.grid.node(*goal)
        t = time.process_time()
        path, runs = self.finder.find_path(s, g, self.grid)
        dt = time.process_time() - t
        if not path:
            return None, runs, dt, "find_path returned no path"
        return polyline_cells([(n.x, n.y, n.z) for n in path]), runs, dt, ""


class PythonMotionPlanning:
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

    def solve(self, start, goal):
        self.planner.start = tuple(int(c) for c in start[: self.dim])
        self.planner.goal = tuple(int(c) for c in goal[: self.dim])
        t = time.process_time()
        _path, info = self.planner.plan()
        dt = time.process_time() - t
        if not info["success"]:
            return None, len(info["expand"]), dt, "plan() reported success False"
        return float(info["length"]), len(info["expand"]), dt, ""


def peers() -> list:
    return [Ours(), PathFinding3D(), PythonMotionPlanning()]


def pick_queries(scen, n: int) -> list:
    """``n`` scenarios at evenly spaced ranks of the optimal length (shortest to longest)."""
    order = sorted(range(len(scen)), key=lambda i: (scen[i].optimal, i))
    if n >= len(order):
        return [scen[i] for i in order]
    return [scen[order[int(k)]] for k in np.linspace(0, len(order) - 1, n).round()]


def run_map(label: str, grid, queries, planners, repeats: int, log=print) -> list[dict]:
    """Rows (``table.ASTAR_KEYS``) of every planner on every query of one map."""
    rows = []
    for p in planners:
        base = {"map": label, "voxels": int(grid.occ.size), "planner": p.name, "move_rule": p.move_rule}
        t0 = time.perf_counter()
        try:
            p.prepare(grid)
            p.solve(queries[0].start, queries[0].goal)  # warm-up: compile / load, fault in buffers
        except PeerUnavailable as exc:
            log(f"  {p.name}: {exc}")
            rows.append({**base, "query": -1, "status": "unavailable", "message": str(exc),
                         "length_cells": float("nan"), "optimal_cells": float("nan"), "expansions": 0, "cpu_s": 0.0})
            continue
        except Exception as exc:  # noqa: BLE001 - a peer that breaks on set-up is reported as such
            msg = f"set-up failed: {exc!r}"
            log(f"  {p.name}: {msg}")
            rows.append({**base, "query": -1, "status": "unavailable", "message": msg,
                         "length_cells": float("nan"), "optimal_cells": float("nan"), "expansions": 0, "cpu_s": 0.0})
            continue
        log(f"  {p.name}: set up in {time.perf_counter() - t0:.1f} s")
        for s in queries:
            row = {**base, "query": s.index, "optimal_cells": float(s.optimal)}
            try:
                runs = [p.solve(s.start, s.goal) for _ in range(repeats)]
            except Exception as exc:  # noqa: BLE001 - recorded as a row, never a crash
                rows.append({**row, "status": "error", "message": repr(exc), "length_cells": float("nan"),
                             "expansions": 0, "cpu_s": float("nan")})
                continue
            length, exp, _dt, msg = runs[0]
            cpu = float(np.median([r[2] for r in runs]))
            rows.append({**row, "status": "ok" if length is not None else "no_path", "message": msg,
                         "length_cells": float("nan") if length is None else float(length),
                         "expansions": int(exp), "cpu_s": cpu})
        done = [r for r in rows if r["planner"] == p.name and r["status"] == "ok"]
        log(f"  {p.name}: {len(done)}/{len(queries)} solved, {sum(r['cpu_s'] for r in done):.3f} s CPU")
    return rows
