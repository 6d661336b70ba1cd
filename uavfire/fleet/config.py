"""``conf/fleet/*.yaml``: the fleet of one fire and how its flights are deconflicted.

:class:`FleetConfig` is registered in Hydra's ConfigStore as ``fleet/fleet_schema``
by :mod:`uavfire.config`. Range checks run in ``__post_init__`` and name the key
(``fleet.<key>``); see docs/fleet.md for the reasoning behind each default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

from uavfire.errors import check

ROLES = ("suppression", "reconnaissance", "relay", "supply")
METHODS = ("resolve", "sipp")
AVAILABILITY = ("independent", "shared")


def _roles() -> list:
    return ["suppression", "reconnaissance"]


@dataclass
class FleetConfig:
    """The fleet flown to each fire (sections 2.2, 4.3; docs/fleet.md).

    Attributes
    ----------
    size : int
        UAVs per fire (the paper: 2, one suppression and one reconnaissance).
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
        Sample spacing of the smoothed curves.
    availability : str
        ``independent``: a fresh fleet per fire (the paper); ``shared``: a finite
        fleet busy until back and turned around (used by the experiment loop).
    turnaround_s : float
        Time on the ground between two missions of one UAV (``shared`` only).
    on_station_s : float
        Time each UAV works at the fire after arriving (suppression, monitoring).
        Its station stays reserved that long; it counts against endurance, and in
        ``shared`` mode the UAV is busy until it is back and turned around.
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
    inflate: bool = True

    def __post_init__(self):
        check(isinstance(self.size, int) and self.size >= 1, "fleet.size", self.size, "must be an integer >= 1")
        check(len(self.roles) >= 1, "fleet.roles", list(self.roles), "must name at least one role")
        for r in self.roles:
            check(r in ROLES, "fleet.roles", r, f"allowed: {', '.join(ROLES)}")
        check(math.isfinite(self.launch_interval_s) and self.launch_interval_s >= 0,
              "fleet.launch_interval_s", self.launch_interval_s, "must be >= 0")
        if len(self.launch_times_s):
            check(len(self.launch_times_s) == self.size, "fleet.launch_times_s", list(self.launch_times_s),
                  f"must give one time per UAV (fleet.size={self.size}) or be empty")
            for t in self.launch_times_s:
                check(math.isfinite(t) and t >= 0, "fleet.launch_times_s", t, "launch times must be >= 0")
        check(math.isfinite(self.d_min_m) and self.d_min_m > 0, "fleet.d_min_m", self.d_min_m, "must be > 0")
        check(self.method in METHODS, "fleet.method", self.method, f"allowed: {', '.join(METHODS)}")
        check(self.max_rounds >= 1, "fleet.max_rounds", self.max_rounds, "must be >= 1")
        check(self.max_shift_layers >= 0, "fleet.max_shift_layers", self.max_shift_layers, "must be >= 0")
        check(self.max_wait_s >= 0, "fleet.max_wait_s", self.max_wait_s, "must be >= 0")
        check(self.sipp_max_expansions >= 1, "fleet.sipp_max_expansions", self.sipp_max_expansions, "must be >= 1")
        check(math.isfinite(self.smooth_spacing_m) and self.smooth_spacing_m > 0,
              "fleet.smooth_spacing_m", self.smooth_spacing_m, "must be > 0")
        check(self.availability in AVAILABILITY, "fleet.availability", self.availability,
              f"allowed: {', '.join(AVAILABILITY)}")
        check(math.isfinite(self.turnaround_s) and self.turnaround_s >= 0, "fleet.turnaround_s",
              self.turnaround_s, "must be >= 0")
        check(self.on_station_s >= 0, "fleet.on_station_s", self.on_station_s,
              "must be >= 0 seconds (.inf: the station is held for good)")
        if self.shared_fleet_size is not None:
            check(self.shared_fleet_size >= self.size, "fleet.shared_fleet_size", self.shared_fleet_size,
                  f"must be >= fleet.size={self.size} (a fire needs a full fleet)")

    def role(self, k: int) -> str:
        """Role of UAV ``k`` (roles cycle when fewer than ``size`` are given)."""
        return self.roles[k % len(self.roles)]

    def launch_offsets_s(self) -> list:
        """Ready time of each UAV relative to the fire's ``t0_s``."""
        if len(self.launch_times_s):
            return [float(t) for t in self.launch_times_s]
        return [k * float(self.launch_interval_s) for k in range(self.size)]
