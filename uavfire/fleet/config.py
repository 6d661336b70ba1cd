"""``conf/fleet/*.yaml``: the fleet of one fire and how its flights are deconflicted.

:class:`FleetConfig` is registered in Hydra's ConfigStore as ``fleet/fleet_schema``
by :mod:`uavfire.config`. Range checks run in ``__post_init__`` and name the key
(``fleet.<key>``); see docs/fleet.md for the reasoning behind each default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

from uavfire.errors import check, check_int, check_range

ROLES = ("suppression", "reconnaissance", "relay", "supply")
METHODS = ("resolve", "sipp")
AVAILABILITY = ("independent", "shared")


#: upper ends of the documented ranges (docs/fleet.md "Allowed values")
MAX_FLEET = 100
MAX_TIME_S = 86_400.0
MAX_D_MIN_M = 100.0
MAX_ROUNDS = 10_000
MAX_SHIFT_LAYERS = 100
MAX_SIPP_EXPANSIONS = 10**10
MIN_SPACING_M, MAX_SPACING_M = 0.01, 100.0
#: the most smoothed samples one flight may have: a flight is at most ``uav.range_m``
#: long, so ``range_m / smooth_spacing_m`` bounds its samples (and trajectory rows);
#: 10^6 allows 1.5 cm spacing over the M300's 15 km
MAX_SAMPLES_PER_FLIGHT = 1_000_000


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _roles() -> list:
    return ["suppression", "reconnaissance"]


@dataclass
class FleetConfig:
    """The fleet flown to each fire (sections 2.2, 4.3; docs/fleet.md).

    Attributes
    ----------
    size : int
        UAVs per fire (the paper: 2, one suppression and one reconnaissance), in [1, 100].
        Every range is listed in docs/fleet.md "Allowed values".
    roles : list of str
        Role of each UAV in priority (planning) order; shorter than ``size`` is
        cycled, so ``size=8`` with the default gives 4 + 4.
    launch_interval_s : float
        Stagger between consecutive launches from the shared base voxel, used
        when ``launch_times_s`` is empty: UAV ``k`` is ready at ``t0 + k * interval``.
    launch_times_s : list of float
        Explicit ready times relative to the fire's ``t0_s`` (one per UAV).
    d_min_m : float
        UAV-UAV separation D_min of eq. 12. 5 m: one cell, about six rotor spans of
        the M300 RTK (0.81 m), far above its RTK position error (cm) and hover
        drift (< 0.5 m); see docs/fleet.md.
    method : str
        ``resolve``: plan, then resolve conflicts by hover-wait or altitude shift
        (the paper's section 4.3); ``sipp``: Safe Interval Path Planning.
    max_rounds : int
        Conflict-resolution rounds per UAV before the flight is ``infeasible``.
    max_shift_layers : int
        Largest altitude shift (layers up or down) tried for one conflict.
    max_wait_s : float
        Largest total wait (ground hold + hover) of one UAV.
    sipp_max_expansions : int
        SIPP state-expansion budget per UAV (then status ``timeout``).
    smooth : bool
        Smooth the final trajectories (eq. 17) and re-check them.
    smooth_spacing_m : float
        Sample spacing of the smoothed curves, in [0.01, 100] m, with
        ``uav.range_m / smooth_spacing_m`` at most :data:`MAX_SAMPLES_PER_FLIGHT`.
    availability : str
        ``independent``: a fresh fleet per fire (the paper); ``shared``: a finite
        fleet busy until back and turned around (used by the experiment loop).
    turnaround_s : float
        Time on the ground between two missions of one UAV (``shared`` only).
    on_station_s : float
        Time each UAV works at the fire after arriving (suppression, monitoring).
        Its station stays reserved that long; it counts against endurance, and in
        ``shared`` mode the UAV is busy until it is back and turned around.
    reserve_returns : bool
        Fly each UAV home after ``on_station_s`` (its outbound grid path reversed) and
        reserve that return like an outbound flight (:mod:`uavfire.fleet.returns`);
        off, or with ``on_station_s = inf``, only the outbound flight and the station
        are reserved.
    inflate : bool
        Plan on the grid inflated by ``d_min_m`` (:func:`uavfire.grid.inflate`), so
        every grid waypoint keeps the obstacle clearance of eq. 12 by construction.
    """

    size: int = 2
    roles: List[str] = field(default_factory=_roles)
    launch_interval_s: float = 5.0
    launch_times_s: List[float] = field(default_factory=list)
    d_min_m: float = 5.0
    method: str = "resolve"
    max_rounds: int = 200
    max_shift_layers: int = 3
    max_wait_s: float = 600.0
    sipp_max_expansions: int = 50_000_000
    smooth: bool = True
    smooth_spacing_m: float = 1.0
    availability: str = "independent"
    turnaround_s: float = 300.0
    #: fleet size for ``availability=shared`` (None: ``size``)
    shared_fleet_size: Optional[int] = None
    on_station_s: float = 600.0
    reserve_returns: bool = True
    inflate: bool = True

    def __post_init__(self):
        check_int("fleet.size", self.size, 1, MAX_FLEET)
        check(len(self.roles) >= 1, "fleet.roles", list(self.roles), "must name at least one role")
        for r in self.roles:
            check(r in ROLES, "fleet.roles", r, f"allowed: {', '.join(ROLES)}")
        check_range("fleet.launch_interval_s", self.launch_interval_s, 0.0, MAX_TIME_S)
        if len(self.launch_times_s):
            check(len(self.launch_times_s) == self.size, "fleet.launch_times_s", list(self.launch_times_s),
                  f"must give one time per UAV (fleet.size={self.size}) or be empty")
            for t in self.launch_times_s:
                check_range("fleet.launch_times_s", t, 0.0, MAX_TIME_S)
        check_range("fleet.d_min_m", self.d_min_m, 0.0, MAX_D_MIN_M, lo_open=True)
        check(self.method in METHODS, "fleet.method", self.method, f"allowed: {', '.join(METHODS)}")
        check_int("fleet.max_rounds", self.max_rounds, 1, MAX_ROUNDS)
        check_int("fleet.max_shift_layers", self.max_shift_layers, 0, MAX_SHIFT_LAYERS)
        check_range("fleet.max_wait_s", self.max_wait_s, 0.0, MAX_TIME_S)
        check_int("fleet.sipp_max_expansions", self.sipp_max_expansions, 1, MAX_SIPP_EXPANSIONS)
        check_range("fleet.smooth_spacing_m", self.smooth_spacing_m, MIN_SPACING_M, MAX_SPACING_M)
        check(self.availability in AVAILABILITY, "fleet.availability", self.availability,
              f"allowed: {', '.join(AVAILABILITY)}")
        check_range("fleet.turnaround_s", self.turnaround_s, 0.0, MAX_TIME_S)
        # .inf is meaningful here (the station is held for good); anything else is a finite time
        if self.on_station_s != math.inf:
            check(_is_number(self.on_station_s) and math.isfinite(self.on_station_s)
                  and 0 <= self.on_station_s <= MAX_TIME_S, "fleet.on_station_s", self.on_station_s,
                  f"must be a number of seconds in [0, {MAX_TIME_S:g}], or .inf (the station is held for good)")
        if self.shared_fleet_size is not None:
            check_int("fleet.shared_fleet_size", self.shared_fleet_size, 1, MAX_FLEET)
            check(self.shared_fleet_size >= self.size, "fleet.shared_fleet_size", self.shared_fleet_size,
                  f"must be >= fleet.size={self.size} (a fire needs a full fleet)")

    def check_flight(self, uav) -> None:
        """Refuse a smoothing spacing whose samples per flight would exceed :data:`MAX_SAMPLES_PER_FLIGHT`.

        A flight is at most ``uav.range_m`` long, so ``range_m / smooth_spacing_m``
        bounds the samples of one smoothed flight.
        """
        if not self.smooth:
            return
        n = uav.range_m / self.smooth_spacing_m
        check(
            n <= MAX_SAMPLES_PER_FLIGHT,
            "fleet.smooth_spacing_m",
            self.smooth_spacing_m,
            f"uav.range_m={uav.range_m:g} / smooth_spacing_m gives up to {n:,.0f} samples per flight; the cap is "
            f"{MAX_SAMPLES_PER_FLIGHT:,} (spacing >= {uav.range_m / MAX_SAMPLES_PER_FLIGHT:g} m)",
        )

    def role(self, k: int) -> str:
        """Role of UAV ``k`` (roles cycle when fewer than ``size`` are given)."""
        return self.roles[k % len(self.roles)]

    def launch_offsets_s(self) -> list:
        """Ready time of each UAV relative to the fire's ``t0_s``."""
        if len(self.launch_times_s):
            return [float(t) for t in self.launch_times_s]
        return [k * float(self.launch_interval_s) for k in range(self.size)]
