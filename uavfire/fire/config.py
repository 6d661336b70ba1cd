"""``conf/fire/*.yaml``: the fire risk model and event stream (paper section 3.1).

:class:`FireConfig` is registered in Hydra's ConfigStore as ``fire/fire_schema``
by :mod:`uavfire.config`. Range checks run in ``__post_init__`` and name the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict

from uavfire.errors import check, check_range

_TYPES = ("commercial", "highrise_residential", "single_storey", "villa")
#: the two fire classes of section 3.1, in this order everywhere (codes 0, 1 in :mod:`uavfire.fire.risk`):
#: fires in commercial high-rises above ladder-truck reach, and fires in dense residential areas
FIRE_CLASSES = ("commercial_highrise", "dense_residential")
#: tolerance of ``sum(class_shares) == 1`` (shares typed as decimals, e.g. 0.3 + 0.7)
SHARE_SUM_TOL = 1e-6


#: upper ends of the documented ranges (docs/model.md "Allowed values")
MAX_WEIGHT = 1000.0
MAX_RADIUS_M = 10_000.0
MAX_STANDOFF_M = 100.0
MAX_HEIGHT_M = 10_000.0  # above every building: no commercial fire
MAX_RATE_PER_DAY = 1000.0
#: the most fires one run may expect (``rate x days``): each is a planned mission, so
#: this caps a run's work (at ~1 s per mission, a few hours); a year of the large preset
#: expects 2 190
MAX_FIRES_PER_RUN = 10_000


def _rates() -> dict:
    return {"small": 2.0, "dual": 4.0, "large": 6.0}


def _shares() -> dict:
    return {"commercial_highrise": 0.5, "dense_residential": 0.5}


def _population() -> dict:
    return {"commercial": 0.6, "highrise_residential": 1.0, "single_storey": 0.5, "villa": 0.25}


@dataclass
class FireConfig:
    """Fire model parameters; see docs/model.md "Fire model" for the reasoning."""

    name: str = "default"
    #: weights of building density B and population density N in P_base (eq. 4), in [0, 1000]
    alpha: float = 1.0
    beta: float = 1.0
    #: radius of the moving window over which B (built fraction of ground) is measured, (0, 10 000] m
    density_radius_m: float = 100.0
    #: per building type, the population weight of a cluster in N(x, y)
    population_weight: Dict[str, float] = field(default_factory=_population)
    #: ladder-truck reach, [0, 10 000] m: a commercial high-rise fire burns in a commercial
    #: building taller than this, on a floor whose centre is at least this high (section 3.1)
    commercial_min_height_m: float = 80.0
    #: rescue-suitable: residential buildings where B >= this ("dense residential"), in [0, 1]
    dense_min_b: float = 0.25
    #: Poisson rate of rescue-relevant fires per day, per city type, in (0, 1000]
    rate_per_day: Dict[str, float] = field(default_factory=_rates)
    #: rate for a city type not listed in rate_per_day
    default_rate_per_day: float = 3.0
    #: stand-off D_min of the goal voxel from the facade (eq. 12), in (0, 100] m
    standoff_m: float = 10.0
    #: share of the fires in each class (FIRE_CLASSES), each in [0, 1], summing to 1; a class
    #: the city has no suitable voxel for gets none (docs/model.md "Fire classes")
    class_shares: Dict[str, float] = field(default_factory=_shares)
    #: a residential fire whose facade stand-off is blocked may be served from the street or
    #: above the roof edge, at most this far from the burning voxel, in [standoff_m, 100] m
    residential_max_standoff_m: float = 30.0

    def __post_init__(self):
        for key in ("alpha", "beta"):
            check_range(f"fire.{key}", getattr(self, key), 0.0, MAX_WEIGHT)
        check(
            self.alpha + self.beta > 0,
            "fire.alpha/beta",
            (self.alpha, self.beta),
            "alpha = beta = 0 makes eq. 4 undefined (0 / 0); at least one must be > 0",
        )
        check_range("fire.density_radius_m", self.density_radius_m, 0.0, MAX_RADIUS_M, lo_open=True)
        # D_min beyond 100 m leaves no free stand-off beside most buildings of a city block
        check_range("fire.standoff_m", self.standoff_m, 0.0, MAX_STANDOFF_M, lo_open=True)
        check_range("fire.dense_min_b", self.dense_min_b, 0.0, 1.0)
        check_range("fire.commercial_min_height_m", self.commercial_min_height_m, 0.0, MAX_HEIGHT_M)
        for k, v in dict(self.population_weight).items():
            check(k in _TYPES, "fire.population_weight", k, f"allowed types: {', '.join(_TYPES)}")
            check_range(f"fire.population_weight.{k}", v, 0.0, MAX_WEIGHT)
        for k, v in dict(self.rate_per_day).items():
            check_range(f"fire.rate_per_day.{k}", v, 0.0, MAX_RATE_PER_DAY, lo_open=True)
        check_range("fire.default_rate_per_day", self.default_rate_per_day, 0.0, MAX_RATE_PER_DAY, lo_open=True)
        shares = dict(self.class_shares)
        for k, v in shares.items():
            check(k in FIRE_CLASSES, "fire.class_shares", k, f"allowed classes: {', '.join(FIRE_CLASSES)}")
            check_range(f"fire.class_shares.{k}", v, 0.0, 1.0)
        for k in FIRE_CLASSES:
            check(k in shares, "fire.class_shares", shares, f"must give a share for every class ({', '.join(FIRE_CLASSES)})")
        total = sum(shares.values())
        check(abs(total - 1.0) <= SHARE_SUM_TOL, "fire.class_shares", shares,
              f"the shares must sum to 1 (they sum to {total:g})")
        check_range("fire.residential_max_standoff_m", self.residential_max_standoff_m, self.standoff_m, MAX_STANDOFF_M)

    def check_period(self, city_type: str, days: float) -> None:
        """Refuse a period whose expected fire count (``rate x days``) exceeds :data:`MAX_FIRES_PER_RUN`."""
        rate = self.rate_for(city_type)
        key = f"fire.rate_per_day.{city_type}" if city_type in self.rate_per_day else "fire.default_rate_per_day"
        expect = rate * days
        check(
            expect <= MAX_FIRES_PER_RUN,
            "days",
            days,
            f"{key}={rate:g} x days={days:g} expects {expect:,.0f} fires in one run; the cap is "
            f"{MAX_FIRES_PER_RUN:,} (lower the rate or days, or split the period over seeds)",
        )

    def shares(self) -> "list[float]":
        """The class shares in :data:`FIRE_CLASSES` order."""
        return [float(self.class_shares[k]) for k in FIRE_CLASSES]

    def rate_for(self, city_type: str) -> float:
        """Poisson rate (fires per day) for ``city_type``."""
        return float(self.rate_per_day.get(city_type, self.default_rate_per_day))
