"""Planners: one module per planner, each a config dataclass, a planner class and its kernel.

:data:`PLANNERS` maps a ``planner.name`` to its class; :data:`PLANNER_CONFIGS` to
its config schema (registered in Hydra's ConfigStore by :mod:`uavfire.config`).
"""

from __future__ import annotations

from uavfire.errors import check
from uavfire.planners.apf import APF, APFConfig
from uavfire.planners.astar import AStar, AStarConfig
from uavfire.planners.improved_astar import ImprovedAStar, ImprovedAStarConfig
from uavfire.planners.rrt_star import RRTStar, RRTStarConfig
from uavfire.planners.weighted_astar import WeightedAStar, WeightedAStarConfig

PLANNERS = {"astar": AStar, "improved_astar": ImprovedAStar, "weighted_astar": WeightedAStar, "rrt_star": RRTStar,
            "apf": APF}
PLANNER_CONFIGS = {"astar": AStarConfig, "improved_astar": ImprovedAStarConfig, "weighted_astar": WeightedAStarConfig,
                   "rrt_star": RRTStarConfig, "apf": APFConfig}


def make_planner(cfg):
    """Build the planner a resolved planner config names."""
    check(cfg.name in PLANNERS, "planner.name", cfg.name, f"allowed: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[cfg.name].from_config(cfg)
