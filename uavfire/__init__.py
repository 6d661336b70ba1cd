"""uavfire: a benchmarking harness for multi-UAV urban fire-rescue path planning.

The Python API (:mod:`uavfire.api`), one call per job::

    from uavfire import build_city, sample_fires, fire_problem, plan, plan_fleet, load_results, draw

    city = build_city("small", seed=0)
    fires = sample_fires(city, days=1.0)
    problem = fire_problem(city, fires.iloc[0])
    paths = {name: plan(problem, name) for name in ("astar", "improved_astar")}
    draw(city, paths, "fire0.png")

``Problem`` and ``PlanResult`` are what every planner takes and returns
(:mod:`uavfire.problem`); the planner classes (``AStar``, ``ImprovedAStar``,
``WeightedAStar``, ``RRTStar``, ``APF``) can be built and called directly.
Names are imported on first use, so ``import uavfire`` itself loads no numba.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uavfire._version import __version__

#: public name -> the module that defines it (imported on first access, PEP 562)
_API = {
    **{n: "uavfire.api" for n in ("build_city", "config", "draw", "fire_problem", "load_results", "make_planner",
                                  "plan", "plan_fleet", "sample_fires")},
    **{n: "uavfire.problem" for n in ("Problem", "PlanResult", "Status")},
    **{n: "uavfire.planners" for n in ("Planner", "AStar", "AStarConfig", "ImprovedAStar", "ImprovedAStarConfig", "WeightedAStar",
                                       "WeightedAStarConfig", "RRTStar", "RRTStarConfig", "APF", "APFConfig")},
    "City": "uavfire.city",
    "FleetResult": "uavfire.fleet",
    "ConfigError": "uavfire.errors",
}

__all__ = ["__version__", *sorted(_API)]


def __getattr__(name: str):
    mod = _API.get(name)
    if mod is None:
        raise AttributeError(f"module 'uavfire' has no attribute {name!r}")
    if mod == "uavfire.api":
        from uavfire import api as m
    elif mod == "uavfire.problem":
        from uavfire import problem as m
    elif mod == "uavfire.planners":
        from uavfire import planners as m
    elif mod == "uavfire.city":
        from uavfire import city as m
    elif mod == "uavfire.fleet":
        from uavfire import fleet as m
    else:
        from uavfire import errors as m
    value = getattr(m, name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))


if TYPE_CHECKING:  # for type checkers and IDEs; at run time the names load on first use
    from uavfire.api import (build_city, config, draw, fire_problem, load_results, make_planner, plan, plan_fleet,
                             sample_fires)
    from uavfire.city import City
    from uavfire.errors import ConfigError
    from uavfire.fleet import FleetResult
    from uavfire.planners import (APF, APFConfig, AStar, AStarConfig, ImprovedAStar, ImprovedAStarConfig, Planner,
                                  RRTStar, RRTStarConfig, WeightedAStar, WeightedAStarConfig)
    from uavfire.problem import PlanResult, Problem, Status
