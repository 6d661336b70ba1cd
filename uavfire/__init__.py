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

import os
import sys
from typing import TYPE_CHECKING

from uavfire._version import __version__


def _numpy_without_huge_pages() -> None:
    """Ask numpy not to back its arrays with transparent huge pages (unless the user chose).

    numpy marks every array of 4 MB or more for 2 MB huge pages (``madvise``) where the kernel's
    THP mode is ``madvise``. uavfire's large arrays are mostly touched sparsely (search state
    on 100 M-voxel grids, reservations, fields), and a sweep worker runs 150 jobs in one
    process, so 2 MB pages that one touched voxel or one surviving chunk keeps resident add
    up: on the paper sweep (this machine, THP ``madvise``) the largest per-run peak fell from
    1,153 MB to 940 MB, the large city's per-planner medians from 846-993 MB to 698-825 MB,
    with the same planning time (docs/benchmarks.md, "Huge pages"). ``NUMPY_MADVISE_HUGEPAGE``
    is read when numpy is imported and inherited by worker processes; if numpy came first,
    its switch is turned off directly. A value the user set is kept.
    """
    if "NUMPY_MADVISE_HUGEPAGE" in os.environ:
        return
    os.environ["NUMPY_MADVISE_HUGEPAGE"] = "0"
    np = sys.modules.get("numpy")
    if np is not None:
        core = getattr(np, "_core", None) or getattr(np, "core", None)
        switch = getattr(getattr(core, "multiarray", None), "_set_madvise_hugepage", None)
        if switch is not None:
            switch(False)


_numpy_without_huge_pages()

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
