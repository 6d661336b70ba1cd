"""The names of :mod:`uavfire.fleet`, for type checkers and IDEs; at run time ``__init__.py``
loads each on first use from the module named here (lazy_loader.attach_stub)."""

from .check import SeparationViolation, check_separation
from .config import FleetConfig
from .deconflict import ResolveStats, TimedPath, resolve_conflicts
from .goals import assign_goals
from .plan import FleetResult, LegResult, fleet_radius_m, plan_fleet
from .reservations import Conflict, Reservations, required_radius_m
from .sipp import sipp_plan

__all__ = [
    "Conflict",
    "FleetConfig",
    "FleetResult",
    "LegResult",
    "Reservations",
    "ResolveStats",
    "SeparationViolation",
    "TimedPath",
    "assign_goals",
    "check_separation",
    "fleet_radius_m",
    "plan_fleet",
    "required_radius_m",
    "resolve_conflicts",
    "sipp_plan",
]
