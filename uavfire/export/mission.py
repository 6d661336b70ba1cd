"""One flown leg as a MAVLink mission: take-off, waypoints, hover-waits, station, way home.

A leg's flown trajectory (the ``smoothed`` rows of the trajectories table: the
smoothed curve, or the grid path where smoothing was rejected) becomes, in order
(docs/export.md "Mission items"):

1. ``NAV_TAKEOFF`` (22) at the base, to the altitude where the take-off climb ends
   (the vertical shaft above the pad);
2. the trajectory thinned by Douglas-Peucker (:mod:`uavfire.export.thin`) as
   ``NAV_WAYPOINT`` (16) items; a hover-wait point (a repeated position) is a
   ``NAV_LOITER_TIME`` (19) with the wait as its time;
3. the station (the trajectory's last point): ``NAV_LOITER_TIME`` for
   ``fleet.on_station_s`` (a plain waypoint when that is 0);
4. home: ``path`` (default) flies the thinned waypoints back in reverse, as the
   model's return leg does (``legs.return_length_m``), and ends with ``NAV_LAND``
   (21) at the base; ``rtl`` ends with ``RETURN_TO_LAUNCH`` (20) instead, which
   flies a straight line at the autopilot's RTL altitude and is safe only where
   that altitude clears every building.

Altitudes are relative to home (``MAV_FRAME_GLOBAL_RELATIVE_ALT``): the world's
``z`` (height above the city's ground). Home is the base column on the ground,
at ``origin_alt_m`` AMSL.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uavfire.errors import ConfigError, check
from uavfire.export.thin import TOLERANCE_M, douglas_peucker
from uavfire.geo import GeoFrame

NAV_WAYPOINT = 16
NAV_LOITER_TIME = 19
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
#: MAV_FRAME values: home is absolute (AMSL), items relative to home, RTL has no position
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
RETURN_MODES = ("path", "rtl")
#: positions this close (m) are the same point: a hover-wait, or the take-off column
SAME_M = 1e-6


@dataclass(frozen=True)
class MissionItem:
    """One mission item; ``x_m, y_m, z_m`` is its world position (NaN for RTL)."""

    command: int
    x_m: float
    y_m: float
    z_m: float
    lat_deg: float
    lon_deg: float
    #: hold / loiter time for NAV_LOITER_TIME, seconds
    param1: float = 0.0
    frame: int = FRAME_GLOBAL_RELATIVE_ALT

    @property
    def alt_m(self) -> float:
        """Altitude relative to home (0 for a position-less item)."""
        return 0.0 if np.isnan(self.z_m) else float(self.z_m)


@dataclass
class LegMission:
    """The mission of one UAV on one fire."""

    fire_id: int
    uav: int
    #: when the leg takes off (seconds from the start of day 0): start the mission then
    takeoff_s: float
    home_lat_deg: float
    home_lon_deg: float
    home_alt_amsl_m: float
    items: list = field(default_factory=list)
    #: the thinned waypoints (world metres), outbound, from the end of the climb to the station
    thinned_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


def _hover_waits(t_s: np.ndarray, p: np.ndarray):
    """Collapse repeated points: unique points, the wait at each, and their times."""
    same = np.linalg.norm(np.diff(p, axis=0), axis=1) <= SAME_M
    first = np.concatenate([[True], ~same])
    pts = p[first]
    idx = np.flatnonzero(first)
    last = np.concatenate([idx[1:] - 1, [len(p) - 1]])
    return pts, t_s[last] - t_s[idx]


def leg_mission(t_s, points_m, frame: GeoFrame, *, fire_id: int = 0, uav: int = 0,
                tolerance_m: float = TOLERANCE_M, on_station_s: float = 0.0, return_mode: str = "path") -> LegMission:
    """The mission items of one flown leg (module docstring).

    Parameters
    ----------
    t_s, points_m : arrays (n,), (n, 3)
        The flown trajectory, base first; a hover-wait is a repeated point.
    frame : GeoFrame
        The city's geo-reference.
    tolerance_m : float
        Douglas-Peucker tolerance (every flown point within it of the waypoints' legs).
    on_station_s : float
        Loiter at the station before the way home.
    return_mode : ``path`` or ``rtl``
    """
    check(return_mode in RETURN_MODES, "return", return_mode, f"allowed: {', '.join(RETURN_MODES)}")
    check(np.isfinite(tolerance_m) and tolerance_m > 0, "tolerance_m", tolerance_m, "must be > 0 metres")
    t = np.asarray(t_s, dtype=np.float64)
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    if len(p) < 2 or len(t) != len(p):
        raise ConfigError(f"trajectory of fire {fire_id} uav {uav}: {len(p)} points and {len(t)} times; "
                          "need at least two timed points")
    pts, wait = _hover_waits(t, p)
    # the take-off climb: the leading points straight above the base
    col = np.linalg.norm(pts[:, :2] - pts[0, :2], axis=1) <= SAME_M
    k = int(np.argmin(col)) - 1 if not col.all() else len(pts) - 1
    k = max(k, 0)
    route = pts[k:]
    route_wait = wait[k:]
    keep = route_wait > 0
    idx = douglas_peucker(route, tolerance_m, keep=keep)
    thinned = route[idx]

    base_x, base_y = float(pts[0, 0]), float(pts[0, 1])
    lat, lon, _ = frame.to_wgs84(thinned[:, 0], thinned[:, 1])
    hlat, hlon, _ = frame.to_wgs84(base_x, base_y)
    hlat, hlon = float(hlat), float(hlon)

    def item(cmd, j, p1=0.0):
        x, y, z = thinned[j]
        return MissionItem(cmd, float(x), float(y), float(z), float(lat[j]), float(lon[j]), float(p1))

    items = [MissionItem(NAV_TAKEOFF, base_x, base_y, float(route[0, 2]), hlat, hlon)]
    last = len(idx) - 1
    for j, i in enumerate(idx):
        if j == 0 and route_wait[i] <= 0:
            continue  # the take-off item reaches it
        if j == last:
            items.append(item(NAV_LOITER_TIME, j, on_station_s) if on_station_s > 0 else item(NAV_WAYPOINT, j))
        elif route_wait[i] > 0:
            items.append(item(NAV_LOITER_TIME, j, route_wait[i]))
        else:
            items.append(item(NAV_WAYPOINT, j))
    if return_mode == "rtl":
        items.append(MissionItem(NAV_RETURN_TO_LAUNCH, np.nan, np.nan, np.nan, 0.0, 0.0, frame=FRAME_MISSION))
    else:
        items += [item(NAV_WAYPOINT, j) for j in range(last - 1, -1, -1)]
        items.append(MissionItem(NAV_LAND, base_x, base_y, 0.0, hlat, hlon))
    return LegMission(int(fire_id), int(uav), float(t[0]), hlat, hlon, frame.alt_m, items, thinned)
