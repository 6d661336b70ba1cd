"""``conf/fire/*.yaml``: the fire risk model and event stream (paper section 3.1).

:class:`FireConfig` is registered in Hydra's ConfigStore as ``fire/fire_schema``
by :mod:`uavfire.config`. Range checks run in ``__post_init__`` and name the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict

from uavfire.errors import check

_TYPES = ("commercial", "highrise_residential", "single_storey", "villa")


def _rates() -> dict:
    return {"small": 2.0, "dual": 4.0, "large": 6.0}


def _population() -> dict:
    return {"commercial": 0.6, "highrise_residential": 1.0, "single_storey": 0.5, "villa": 0.25}


@dataclass
class FireConfig:
    """Fire model parameters; see docs/model.md "Fire model" for the reasoning."""

    name: str = "default"
    #: weights of building density B and population density N in P_base (eq. 4)
    alpha: float = 1.0
    beta: float = 1.0
    #: radius of the moving window over which B (built fraction of ground) is measured
    density_radius_m: float = 100.0
    #: per building type, the population weight of a cluster in N(x, y)
    population_weight: Dict[str, float] = field(default_factory=_population)
    #: rescue-suitable: commercial buildings taller than this (ladder-truck reach)
    commercial_min_height_m: float = 80.0
    #: rescue-suitable: residential buildings where B >= this ("dense residential")
    dense_min_b: float = 0.25
    #: Poisson rate of rescue-relevant fires per day, per city type
    rate_per_day: Dict[str, float] = field(default_factory=_rates)
    #: rate for a city type not listed in rate_per_day
    default_rate_per_day: float = 3.0
    #: stand-off D_min of the goal voxel from the facade (eq. 12), metres
    standoff_m: float = 10.0

    def __post_init__(self):
        for key in ("alpha", "beta"):
            v = getattr(self, key)
            check(math.isfinite(v) and v >= 0, f"fire.{key}", v, "must be >= 0")
        check(
            self.alpha + self.beta > 0,
            "fire.alpha/beta",
            (self.alpha, self.beta),
            "alpha = beta = 0 makes eq. 4 undefined (0 / 0); at least one must be > 0",
        )
        check(self.density_radius_m > 0, "fire.density_radius_m", self.density_radius_m, "must be > 0")
        check(self.standoff_m > 0, "fire.standoff_m", self.standoff_m, "must be > 0")
        check(0 <= self.dense_min_b <= 1, "fire.dense_min_b", self.dense_min_b, "must be in [0, 1]")
        check(self.commercial_min_height_m >= 0, "fire.commercial_min_height_m", self.commercial_min_height_m, "must be >= 0")
        for k, v in dict(self.population_weight).items():
            check(k in _TYPES, "fire.population_weight", k, f"allowed types: {', '.join(_TYPES)}")
            check(math.isfinite(v) and v >= 0, f"fire.population_weight.{k}", v, "must be >= 0")
        for k, v in dict(self.rate_per_day).items():
            check(math.isfinite(v) and v > 0, f"fire.rate_per_day.{k}", v, "must be > 0 fires per day")
        check(
            math.isfinite(self.default_rate_per_day) and self.default_rate_per_day > 0,
            "fire.default_rate_per_day",
            self.default_rate_per_day,
            "must be > 0 fires per day",
        )

    def rate_for(self, city_type: str) -> float:
        """Poisson rate (fires per day) for ``city_type``."""
        return float(self.rate_per_day.get(city_type, self.default_rate_per_day))
