"""Urban fire model (paper section 3.1; docs/model.md "Fire model").

Public API::

    risk_map(city, cfg) -> RiskMap                 # B, N, P_base (eq. 4), suitable buildings
    f_h(z_m)                                       # eq. 5
    sample_fires(city, cfg, seed, days) -> DataFrame  # the Poisson event stream
"""

from uavfire.fire.config import FIRE_CLASSES, FireConfig
from uavfire.fire.events import EVENT_COLUMNS, GOAL_KINDS, sample_fires, standoff_cells
from uavfire.fire.risk import RiskMap, f_h, ignition_weights, risk_map

__all__ = ["EVENT_COLUMNS", "FIRE_CLASSES", "GOAL_KINDS", "FireConfig", "RiskMap", "f_h", "ignition_weights", "risk_map", "sample_fires", "standoff_cells"]
