"""The fleet of one fire: reservations, deconfliction, SIPP, separation check.

Public API::

    plan_fleet(grid, base_voxel, goal_voxel, uav, fleet_cfg, planner, t0_s, reservations) -> FleetResult
    check_separation(trajectories, d_min_m, grid=None, dt_s=0.1) -> list[SeparationViolation]
    Reservations(grid, radius_m), required_radius_m(d_min_m, cell_m, max_segment_m)

See docs/fleet.md for the rules and every decision behind them.
"""

from uavfire.fleet.check import SeparationViolation, check_separation
from uavfire.fleet.config import FleetConfig
from uavfire.fleet.deconflict import ResolveStats, TimedPath, resolve_conflicts
from uavfire.fleet.goals import assign_goals
from uavfire.fleet.plan import FleetResult, LegResult, fleet_radius_m, plan_fleet
from uavfire.fleet.reservations import Conflict, Reservations, required_radius_m

__all__ = [
    "Conflict", "FleetConfig", "FleetResult", "LegResult", "Reservations", "ResolveStats", "SeparationViolation",
    "TimedPath", "assign_goals", "check_separation", "fleet_radius_m", "plan_fleet", "required_radius_m",
    "resolve_conflicts", "sipp_plan",
]


def __getattr__(name: str):
    """``sipp_plan`` on first use (PEP 562): a ``fleet.method=resolve`` run never imports SIPP's kernels."""
    if name == "sipp_plan":
        from uavfire.fleet.sipp import sipp_plan

        globals()[name] = sipp_plan
        return sipp_plan
    raise AttributeError(f"module 'uavfire.fleet' has no attribute {name!r}")
