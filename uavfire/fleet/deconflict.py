"""Prioritised planning with the paper's conflict resolution (section 4.3; docs/fleet.md).

A flight is a :class:`TimedPath`: voxel waypoints plus a wait at each waypoint
(``wait_s[0]`` is a ground hold at the base, the others are hover waits). Given
the reservations of the flights planned before it, :func:`resolve_conflicts`
repeatedly finds the *first* conflicting segment and resolves it by the cheaper
of two moves, "whichever arrives earlier":

- **hover-wait**: wait at the waypoint before the conflict (or, if hovering
  there is itself reserved, at an earlier one, down to a ground hold at the base)
  just long enough that the conflicting segment starts after the reserved window;
- **altitude shift**: move the conflicting stretch ``m = 1 .. max_shift_layers``
  layers up or down, with vertical connectors at both ends, if the shifted
  voxels are free, every move is legal and the stretch is then conflict-free.

Each resolution makes the path conflict-free up to and past the old conflict, so
the first conflict moves strictly later; ``max_rounds`` bounds the work. When
neither move works (e.g. the conflict is with a UAV hovering on station for
ever, or the wait would exceed ``max_wait_s``) the flight is ``infeasible``:
a status, never an exception.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uavfire.grid import VoxelGrid, move_allowed
from uavfire.uav import UAVSpec
from uavfire.fleet.reservations import Reservations, _padded_index

#: seconds added past a reserved window so that touching is not overlap in floats
EPS_S = 1e-6


@dataclass
class TimedPath:
    """Voxel waypoints with per-waypoint waits.

    Attributes
    ----------
    vox : ndarray of int64, shape (n, 3)
    wait_s : ndarray of float64, shape (n,)
        Wait before leaving each waypoint; ``wait_s[0]`` is a ground hold (the
        UAV is on its pad, not in the airspace), the last entry is unused.
    ready_s : float
        Earliest take-off (the launch time).
    """

    vox: np.ndarray
    wait_s: np.ndarray
    ready_s: float

    def __post_init__(self):
        self.vox = np.asarray(self.vox, dtype=np.int64).reshape(-1, 3)
        self.wait_s = np.asarray(self.wait_s, dtype=np.float64).reshape(-1)

    def points_m(self, grid: VoxelGrid) -> np.ndarray:
        return grid.voxel_to_world(self.vox)

    def arrival_times_s(self, grid: VoxelGrid, uav: UAVSpec) -> np.ndarray:
        """Arrival time at each waypoint (eq. 8-9 plus waits); ``[0]`` is the take-off."""
        return self._arrivals(uav.segment_times_s(self.points_m(grid)))

    def _arrivals(self, seg: np.ndarray) -> np.ndarray:
        arr = np.empty(len(self.vox))
        arr[0] = self.ready_s + self.wait_s[0]
        if len(seg):
            # departure from i is arrival + wait (wait_s[0] is already in arr[0])
            dep_wait = np.concatenate([[0.0], self.wait_s[1:-1]])
            arr[1:] = arr[0] + np.cumsum(seg + dep_wait)
        return arr

    def takeoff_s(self) -> float:
        return float(self.ready_s + self.wait_s[0])

    def trajectory(self, grid: VoxelGrid, uav: UAVSpec):
        """``(t_s, points_m)`` with a repeated point for each hover wait (waits at the
        base are ground holds: the trajectory starts at take-off)."""
        pts = self.points_m(grid)
        arr = self._arrivals(uav.segment_times_s(pts))
        t = [arr[0]]
        p = [pts[0]]
        for i in range(1, len(pts)):
            t.append(arr[i])
            p.append(pts[i])
            if i < len(pts) - 1 and self.wait_s[i] > 0:
                t.append(arr[i] + self.wait_s[i])
                p.append(pts[i])
        return np.asarray(t), np.asarray(p)

    def expanded(self, grid: VoxelGrid, uav: UAVSpec, hold: bool = True):
        """The timed voxel sequence the conflict kernel reads.

        Returns ``(padded_vox, t_s, wp)``: one entry at take-off, one per arrival,
        one more at the end of each hover wait, and (``hold``) a final entry at
        ``t = inf`` for the hold on station. ``wp[e]`` is the waypoint of entry ``e``.
        """
        n = len(self.vox)
        arr = self._arrivals(uav.segment_times_s(self.points_m(grid)))
        hover = np.zeros(n, bool)
        hover[1 : n - 1] = self.wait_s[1 : n - 1] > 0
        reps = 1 + hover.astype(np.int64)
        wp = np.repeat(np.arange(n), reps)
        t = np.repeat(arr, reps)
        # second entry of a hovering waypoint: end of the wait
        second = np.zeros(len(wp), bool)
        starts = np.cumsum(reps) - reps
        second[starts[hover] + 1] = True
        t[second] += self.wait_s[wp[second]]
        if hold:
            wp = np.append(wp, n - 1)
            t = np.append(t, np.inf)
        pv = _padded_index(grid, self.vox[wp])
        return pv, t, wp

    @property
    def total_wait_s(self) -> float:
        return float(self.wait_s[: max(1, len(self.wait_s) - 1)].sum())


@dataclass
class ResolveStats:
    """What conflict resolution did to one flight."""

    n_conflicts: int = 0
    n_waits: int = 0
    wait_s: float = 0.0
    n_shifts: int = 0
    shift_layers: int = 0
    rounds: int = 0
    log: list = field(default_factory=list)


def _first_index(wp: np.ndarray, w: int) -> int:
    """First expanded entry of waypoint ``w``."""
    return int(np.searchsorted(wp, w, side="left"))


def _try_wait(tp: TimedPath, grid, uav, res: Reservations, owner: int, seg: int, wp: np.ndarray,
              conflict, max_wait_s: float, max_iter: int = 64):
    """Hover-wait candidate for a conflict on expanded segment ``seg``.

    Returns ``(TimedPath, j, d)`` or None. ``j`` is where the wait goes (the
    waypoint before the conflict first, earlier ones if hovering there is
    reserved), ``d`` its length.
    """
    if not np.isfinite(conflict.hi_s):
        return None  # a UAV on station for ever: no wait ends it
    i = int(wp[seg])
    is_wait = wp[seg + 1] == i
    n = len(tp.vox)
    # the wait must clear everything up to the arrival after the conflicting segment
    end_wp = min(i + 1, n - 1)
    j = i - 1 if (is_wait and i > 0) else i
    if i == n - 1:  # the hold on station conflicts: arrive later
        j = n - 2
    budget = max_wait_s - tp.total_wait_s
    _, t_old, _ = tp.expanded(grid, uav)
    while j >= 0:
        # the conflicting segment started at t_old[seg]: shift it past the window
        d = conflict.hi_s - t_old[seg] + EPS_S
        ok_j = False
        for _ in range(max_iter):
            if d > budget + 1e-9:
                return None
            w = tp.wait_s.copy()
            w[j] += d
            cand = TimedPath(tp.vox, w, tp.ready_s)
            pv, t, wp2 = cand.expanded(grid, uav)
            k0 = _first_index(wp2, j)
            k1 = len(pv) - 1 if end_wp == n - 1 else _first_index(wp2, end_wp)
            c = res.first_conflict(pv, t, k0, k1, ignore=(owner, owner))
            if c is None:
                ok_j = True
                break
            if not np.isfinite(c.hi_s):
                break
            if wp2[c.segment] == j and wp2[c.segment + 1] == j:
                break  # hovering at j is reserved: wait earlier
            d += c.hi_s - t[c.segment] + EPS_S
        if ok_j:
            return cand, j, d
        j -= 1
    return None


def _shifted(tp: TimedPath, a: int, b: int, m: int):
    """The path with waypoints ``a..b`` moved ``m`` layers (sign = direction).

    Climb (or descend) vertically at ``a - 1``, fly the stretch shifted, return
    vertically at ``b``. Returns (TimedPath, index of the waypoint after the return).
    """
    v = tp.vox
    up = np.array([0, 0, 1 if m > 0 else -1], np.int64)
    k = abs(m)
    climb = v[a - 1] + np.arange(1, k + 1)[:, None] * up
    stretch = v[a : b + 1] + k * up
    back = v[b] + np.arange(k - 1, -1, -1)[:, None] * up
    vox = np.vstack([v[:a], climb, stretch, back, v[b + 1 :]])
    w = np.concatenate([tp.wait_s[:a], np.zeros(k), tp.wait_s[a : b + 1], np.zeros(k), tp.wait_s[b + 1 :]])
    # the returned waypoint v[b] (last of `back`) keeps no wait: the stretch's waits moved up
    return TimedPath(vox, w, tp.ready_s), a + k + (b - a + 1) + k - 1


def _path_legal(grid: VoxelGrid, vox: np.ndarray, lo: int, hi: int) -> bool:
    """Waypoints ``lo..hi`` free and every move between them legal (no corner cutting)."""
    for i in range(lo, hi + 1):
        if not grid.is_free(vox[i]):
            return False
    for i in range(max(lo - 1, 0), min(hi, len(vox) - 2) + 1):
        if not move_allowed(grid.occ, vox[i], vox[i + 1] - vox[i]):
            return False
    return True


def _try_shifts(tp: TimedPath, grid, uav, res: Reservations, owner: int, seg: int, wp: np.ndarray,
                pv: np.ndarray, t: np.ndarray, max_layers: int, max_stretch: int = 64):
    """Altitude-shift candidates for a conflict on expanded segment ``seg``."""
    n = len(tp.vox)
    i = int(wp[seg])
    if i >= n - 1 or max_layers < 1:
        return []  # the goal itself cannot move
    # stretch: the conflicting segment and the conflicting ones right after it
    a, b = i, min(i + 1, n - 2)
    e = seg + 1
    while b < n - 2 and b - a < max_stretch and e < len(pv) - 2:
        c = res.first_conflict(pv, t, e, e + 1, ignore=(owner, owner))
        if c is None:
            break
        b = min(int(wp[e + 1]), n - 2)
        e += 1
    a = max(a, 1)
    if a > b:
        return []
    out = []
    for k in range(1, max_layers + 1):
        for sign in (1, -1):
            cand, after = _shifted(tp, a, b, sign * k)
            if not _path_legal(grid, cand.vox, a, after):
                continue
            pv2, t2, wp2 = cand.expanded(grid, uav)
            k0 = _first_index(wp2, a - 1)
            k1 = min(_first_index(wp2, after + 1), len(pv2) - 1)
            if res.first_conflict(pv2, t2, k0, k1, ignore=(owner, owner)) is None:
                out.append((cand, sign * k))
        if out:
            break  # a larger shift than the smallest working one only costs more
    return out


def resolve_conflicts(grid: VoxelGrid, uav: UAVSpec, res: Reservations, owner: int, path_vox, ready_s: float,
                      max_rounds: int = 200, max_shift_layers: int = 3, max_wait_s: float = 600.0):
    """Make one flight conflict-free against ``res`` (the paper's section 4.3).

    Parameters
    ----------
    grid, uav : VoxelGrid, UAVSpec
    res : Reservations
        Flights planned before this one (this ``owner``'s own intervals are ignored).
    owner : int
    path_vox : array (n, 3)
        The planner's grid path from the base to the goal.
    ready_s : float
        Launch time.
    max_rounds, max_shift_layers, max_wait_s
        Limits (:class:`~uavfire.fleet.config.FleetConfig`).

    Returns
    -------
    tp : TimedPath
        The resolved flight (the last attempt if not ok).
    stats : ResolveStats
    ok : bool
    message : str
        Why not, when ``ok`` is False.
    """
    tp = TimedPath(path_vox, np.zeros(len(path_vox)), float(ready_s))
    st = ResolveStats()
    for rnd in range(max_rounds):
        st.rounds = rnd + 1
        pv, t, wp = tp.expanded(grid, uav)
        c = res.first_conflict(pv, t, ignore=(owner, owner))
        if c is None:
            st.wait_s = tp.total_wait_s
            return tp, st, True, ""
        wait = _try_wait(tp, grid, uav, res, owner, c.segment, wp, c, max_wait_s)
        shifts = _try_shifts(tp, grid, uav, res, owner, c.segment, wp, pv, t, max_shift_layers)
        cands = []
        if wait is not None:
            cands.append((wait[0].arrival_times_s(grid, uav)[-1], 0, "wait", wait))
        for cand, m in shifts:
            cands.append((cand.arrival_times_s(grid, uav)[-1], 1, "shift", (cand, m)))
        if not cands:
            st.wait_s = tp.total_wait_s
            where = tuple(int(x) for x in tp.vox[wp[c.segment]])
            reason = "it hovers on station for ever" if not np.isfinite(c.hi_s) else \
                f"its window ends at {c.hi_s:.1f} s and waiting would exceed fleet.max_wait_s={max_wait_s}"
            return tp, st, False, (
                f"unresolvable conflict with flight {c.owner} near voxel {where} at t={t[c.segment]:.1f} s: "
                f"{reason}, and no altitude shift of up to fleet.max_shift_layers={max_shift_layers} layers is free"
            )
        cands.sort(key=lambda x: (x[0], x[1]))
        _, _, kind, payload = cands[0]
        st.n_conflicts += 1
        if kind == "wait":
            tp, j, d = payload
            st.n_waits += 1
            st.log.append(("wait", j, d))
        else:
            tp, m = payload
            st.n_shifts += 1
            st.shift_layers += abs(m)
            st.log.append(("shift", m))
    st.wait_s = tp.total_wait_s
    return tp, st, False, f"conflicts remain after fleet.max_rounds={max_rounds} resolution rounds"
