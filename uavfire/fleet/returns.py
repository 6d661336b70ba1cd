"""Return flights: reserved like outbound ones (issue 11 item 6; docs/fleet.md "Return flights").

After ``fleet.on_station_s`` on station a UAV flies home. **Decision:** it flies its
outbound *grid* path reversed (every move of a legal path reversed is legal: the move
sets are symmetric, a segment sweeps the same voxels both ways, and the exempt
vertical columns are the same two), leaving at

    depart_s = max(grid arrival, flown arrival) + on_station_s

and that return is deconflicted against every flight planned before it by the same
resolve-after rule (hover-wait, altitude shift,
:func:`uavfire.fleet.deconflict.resolve_conflicts`), whichever method planned the
outbound flight. A wait goes at the station (the UAV stays on station longer), never
on the ground; after landing the UAV is out of the airspace.

**Order.** A fleet's returns are planned after all its outbound flights (and their
smoothing), so each is checked against all of them; later fires are checked
against the returns. Two rules keep a UAV from being boxed in on station:

- its station stays reserved :func:`exit_s` past ``depart_s`` (the time its return
  needs to get ``2 R + cell`` away), so no later UAV of the fleet parks within the
  reservation radius ``R`` just as it must leave, and it can wait there if traffic
  is passing;
- the returns are planned in order of departure; if one fails (an earlier return
  passing a station whose UAV is about to leave), the table is restored and they
  are planned latest departure first; the order with fewer failures is kept, and
  a leg whose return still fails is ``infeasible``.

Returns are planned after the outbound flights rather than one sortie at a time:
later UAVs get the goals nearer the base (:mod:`uavfire.fleet.goals`), right on the
way home of the earlier ones, whose returns can still go round them (altitude
shift) -- a station cannot move out of the way. A planned return (a new search from
the station) was rejected: the reversed path is what
:func:`uavfire.mission.feasibility` already counts for range and endurance, it needs
no planner call, and it keeps the two legs of a sortie over the same ground.
"""

from __future__ import annotations

import numpy as np

from uavfire.fleet.deconflict import resolve_conflicts


def returns_reserved(cfg) -> bool:
    """Whether a fleet with this config flies (and reserves) its return flights."""
    return bool(cfg.reserve_returns) and bool(np.isfinite(cfg.on_station_s))


def return_path(out_vox: np.ndarray) -> np.ndarray:
    """The station, once more (a hover waypoint, where a wait may go), then the outbound path reversed."""
    v = np.asarray(out_vox, dtype=np.int64).reshape(-1, 3)
    return np.vstack([v[-1:], v[::-1]])


def exit_s(path_vox: np.ndarray, grid, uav, radius_m: float) -> float:
    """Time the reversed path needs to get ``2 radius + cell`` from the station (eq. 8-9).

    Beyond that no UAV within ``radius`` of the station can be within ``radius`` of
    the returning one, so the station's reservation may end there.
    """
    back = grid.voxel_to_world(np.asarray(path_vox)[::-1])
    t = uav.waypoint_times_s(back)
    far = np.linalg.norm(back - back[0], axis=1) >= 2.0 * radius_m + grid.cell_m
    return float(t[np.argmax(far)] if far.any() else t[-1])


def departure_s(leg, grid, uav, cfg) -> float:
    """When an ok leg's return leaves: its on-station time after the later of its grid and flown arrivals."""
    flown = leg.trajectory(grid, uav, smoothed=leg.smoothed_used)
    return max(float(leg.arrival_s), float(flown[0][-1])) + float(cfg.on_station_s)


def plan_return(leg, grid, uav, cfg, res, motion=None):
    """Deconflict and reserve one ok leg's return flight; sets ``leg.back``, ``back_stats``, ``depart_s``.

    Returns ``(ok, message)``; when not ok nothing is reserved for the return.
    """
    depart = departure_s(leg, grid, uav, cfg)
    tp, st, ok, why = resolve_conflicts(grid, uav, res, leg.owner, return_path(leg.path), depart, cfg.max_rounds,
                                        cfg.max_shift_layers, cfg.max_wait_s, motion=motion, hold_s=0.0,
                                        airborne=True)
    if not ok:
        return False, f"return flight: {why}"
    leg.back, leg.back_stats, leg.depart_s = tp, st, depart
    t, p = tp.trajectory(grid, uav)
    res.insert(p, t, leg.owner, hold_end_s=float(t[-1]))  # landed: nothing is held at the base
    return True, ""


def plan_returns(legs, grid, uav, cfg, res, motion=None) -> dict:
    """Reserve the returns of a fleet's ok legs (module docstring, "Order").

    Returns ``{leg.uav: message}`` of the legs whose return failed (empty when all flew).
    """
    by_depart = sorted(legs, key=lambda lg: (departure_s(lg, grid, uav, cfg), lg.uav))

    def attempt(order) -> dict:
        failed = {}
        for lg in legs:
            lg.back, lg.back_stats, lg.depart_s = None, None, float("nan")
        for lg in order:
            ok, why = plan_return(lg, grid, uav, cfg, res, motion)
            if not ok:
                failed[lg.uav] = why
        return failed

    snap = res.copy() if len(legs) > 1 else None
    first = attempt(by_depart)
    if not first or snap is None:
        return first
    res.restore(snap)
    second = attempt(by_depart[::-1])
    if len(second) <= len(first):
        return second
    res.restore(snap)
    return attempt(by_depart)


def sortie(leg, grid, uav, smoothed: bool = False):
    """``(t_s, points_m)`` of the whole flight: outbound (grid or flown), on station, return.

    Without a return (not reserved, or not planned) the outbound trajectory alone.
    The return starts with the station twice at its departure time (its first
    waypoint and the repeated hover waypoint, 0 s apart): the only zero-duration
    repeat in a sortie (a hover wait repeats a point with a later time), which
    :func:`outbound_part` uses to split a saved sortie.
    """
    t, p = leg.trajectory(grid, uav, smoothed=smoothed)
    if leg.back is None:
        return t, p
    tb, pb = leg.back.trajectory(grid, uav)
    # on station from arrival until the return leaves (its first point, at depart_s)
    return np.concatenate([t, tb]), np.vstack([p, pb])


def outbound_part(t_s, points_m) -> int:
    """Number of points of a saved sortie (a ``trajectories`` group) before its return.

    The whole trajectory when it has no return (:func:`sortie`).
    """
    t = np.asarray(t_s, dtype=np.float64).reshape(-1)
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    if len(t) < 3:
        return len(t)
    same = np.all(np.abs(np.diff(p, axis=0)) < 1e-9, axis=1) & (np.diff(t) == 0.0)
    k = np.flatnonzero(same[1:] & np.all(np.abs(p[1:-1] - p[:-2]) < 1e-9, axis=1))
    return int(k[0]) + 1 if len(k) else len(t)
