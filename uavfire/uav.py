"""The UAV specification and per-segment flight time (eq. 8-9).

Defaults are the DJI Matrice 300 RTK of the paper's section 5.2.2.
:class:`UAVSpec` is also the structured config of ``conf/uav/*.yaml`` (registered
as ``uav/uav_schema``): one definition for the YAML, the checks and the planners.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from uavfire.errors import check, check_range


#: upper ends of the documented ranges (docs/model.md "Allowed values")
MAX_SPEED_MPS = 150.0
MAX_RANGE_M = 1_000_000.0
MAX_ENDURANCE_S = 86_400.0
MAX_SIZE_M = 100.0


@dataclass
class UAVSpec:
    """Performance limits of one UAV (``conf/uav/*.yaml``).

    Not frozen: Hydra merges command-line overrides into the schema's fields, which
    a frozen dataclass refuses. Treat an instance as read-only all the same.

    Parameters
    ----------
    cruise_mps, ascent_mps, descent_mps : float
        Speeds on level, climbing and descending segments (eq. 9), in (0, 150] m/s.
    max_pitch_deg, max_yaw_deg : float
        Limits of eq. 13 and eq. 14, in (0, 90] and (0, 180] deg. The paper gives
        30 deg pitch and no yaw limit; the yaw default (90 deg per waypoint) is ours
        (docs/model.md).
    range_m, endurance_s : float
        15 km and 55 min for the M300 RTK; in (0, 1e6] m and (0, 86 400] s.
    size_m : tuple of float
        Length, width, height in metres, each in (0, 100].
    """

    name: str = "m300"
    cruise_mps: float = 23.0
    ascent_mps: float = 6.0
    descent_mps: float = 5.0
    max_pitch_deg: float = 30.0
    max_yaw_deg: float = 90.0
    range_m: float = 15_000.0
    endurance_s: float = 55.0 * 60.0
    size_m: Tuple[float, float, float] = (0.81, 0.67, 0.43)

    def __post_init__(self):
        # documented ranges (docs/model.md "Allowed values"): wide enough for any
        # multirotor, and finite, so no speed or budget becomes an endless flight later
        for key in ("cruise_mps", "ascent_mps", "descent_mps"):
            check_range(f"uav.{key}", getattr(self, key), 0.0, MAX_SPEED_MPS, lo_open=True)
        check_range("uav.range_m", self.range_m, 0.0, MAX_RANGE_M, lo_open=True)
        check_range("uav.endurance_s", self.endurance_s, 0.0, MAX_ENDURANCE_S, lo_open=True)
        # a flight-path angle is at most 90 deg; a heading change at most 180 deg
        check_range("uav.max_pitch_deg", self.max_pitch_deg, 0.0, 90.0, lo_open=True)
        check_range("uav.max_yaw_deg", self.max_yaw_deg, 0.0, 180.0, lo_open=True)
        # the YAML gives a list; a tuple keeps the spec comparable and printable as one
        self.size_m = tuple(self.size_m)
        check(len(self.size_m) == 3, "uav.size_m", list(self.size_m), "must be [length_m, width_m, height_m]")
        for i, v in enumerate(self.size_m):
            check_range(f"uav.size_m[{i}]", v, 0.0, MAX_SIZE_M, lo_open=True)

    def segment_times_s(self, points_m: np.ndarray) -> np.ndarray:
        """Time of each segment of a polyline of world points, shape (n-1,) (eq. 8-9).

        Notes
        -----
        Eq. 9 gives a segment the ascent speed when z rises, the descent speed when it
        falls and cruise when level (as printed it swaps the two symbols; its text names
        them the other way round). Read literally, a segment with any height change flies
        its whole length at 6 or 5 m/s: a 190 m chord that descends 15 m would take 38 s
        instead of 8 s. Every trajectory here, a grid path, RRT*'s and APF's chords or a
        smoothed curve, is timed by one rule, the envelope those speeds define (horizontal
        speed at most cruise, climb and descent rate at most ascent and descent), which on
        level and vertical segments is eq. 9 as printed (docs/model.md, "UAV and objectives").
        """
        p = np.ascontiguousarray(np.asarray(points_m, dtype=np.float64).reshape(-1, 3))
        return _segment_times_kernel(p, float(self.cruise_mps), float(self.ascent_mps), float(self.descent_mps))

    def move_times_s(self, offsets) -> np.ndarray:
        """Time of each displacement ``offsets`` (m, shape (k, 3)) by :meth:`segment_times_s`'s rule;
        given in cells, the times are per metre of cell (seconds / ``cell_m``)."""
        d = np.asarray(offsets, dtype=np.float64).reshape(-1, 3)
        pts = np.empty((2 * len(d), 3))
        pts[0::2] = 0.0
        pts[1::2] = d
        return self.segment_times_s(pts)[0::2]

    def waypoint_times_s(self, points_m: np.ndarray, t0_s: float = 0.0) -> np.ndarray:
        """Arrival time at each waypoint of a polyline, starting at ``t0_s``."""
        seg = self.segment_times_s(points_m)
        return t0_s + np.concatenate([[0.0], np.cumsum(seg)])


def _segment_times_kernel(pts, cruise_mps, ascent_mps, descent_mps):
    """:func:`uavfire.flight_time.segment_times_kernel`, imported on the first call, which
    replaces this function by it: the config checks build a UAVSpec without loading numba,
    and later calls cost no import statement (2 us each, some 30,000 calls a seed)."""
    global _segment_times_kernel
    from uavfire.flight_time import segment_times_kernel

    _segment_times_kernel = segment_times_kernel
    return segment_times_kernel(pts, cruise_mps, ascent_mps, descent_mps)
