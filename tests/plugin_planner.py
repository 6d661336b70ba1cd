"""A planner that lives outside uavfire (tests/test_plugin.py loads it by config alone).

It implements only the documented interface: a ``name`` and ``plan(problem) -> PlanResult``.
It flies exact A*'s path and then reports it unchanged, or refuses goals farther than
``max_range_m`` from the start (a parameter, checked in the constructor).
"""

from __future__ import annotations

import numpy as np

from uavfire import AStar, PlanResult, Problem, Status


class RangeLimitedPlanner:
    """Exact A* for goals within ``max_range_m`` (straight line) of the start; ``unreachable`` beyond."""

    name = "range_limited"

    def __init__(self, max_range_m: float = 1e9, max_expansions: int = 200_000_000):
        if not max_range_m > 0:
            raise ValueError(f"max_range_m={max_range_m!r} must be > 0")
        self.max_range_m = float(max_range_m)
        self._astar = AStar(max_expansions=max_expansions)

    def plan(self, problem: Problem) -> PlanResult:
        d = problem.grid.voxel_to_world(problem.goal) - problem.grid.voxel_to_world(problem.start)
        if float(np.linalg.norm(d)) > self.max_range_m:
            return PlanResult(Status.UNREACHABLE, message=f"goal beyond max_range_m={self.max_range_m:g}")
        return self._astar.plan(problem)


class NoPlanMethod:
    name = "no_plan"

    def solve(self, problem):  # not the interface: plan(problem) is
        return None


class ReturnsDict:
    name = "returns_dict"

    def plan(self, problem):
        return {"path": []}
