"""Planners: one module per planner, each a config dataclass, a planner class and its kernel.

:data:`PLANNERS` maps a ``planner.name`` to its class; :data:`PLANNER_CONFIGS` to
its config schema (registered in Hydra's ConfigStore by :mod:`uavfire.config`).
"""

from __future__ import annotations

from uavfire.planners.astar import AStar, AStarConfig

PLANNERS = {"astar": AStar}
PLANNER_CONFIGS = {"astar": AStarConfig}


def make_planner(cfg):
    """Build the planner a resolved planner config names."""
    from uavfire.config import check

    check(cfg.name in PLANNERS, "planner.name", cfg.name, f"allowed: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[cfg.name].from_config(cfg)
