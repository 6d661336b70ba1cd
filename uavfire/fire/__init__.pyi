"""The names of :mod:`uavfire.fire`, for type checkers and IDEs; at run time ``__init__.py``
loads each on first use from the module named here (lazy_loader.attach_stub)."""

from .config import FIRE_CLASSES, FireConfig
from .events import EVENT_COLUMNS, GOAL_KINDS, sample_fires, standoff_cells
from .risk import RiskMap, f_h, ignition_weights, risk_map

__all__ = [
    "EVENT_COLUMNS",
    "FIRE_CLASSES",
    "FireConfig",
    "GOAL_KINDS",
    "RiskMap",
    "f_h",
    "ignition_weights",
    "risk_map",
    "sample_fires",
    "standoff_cells",
]
