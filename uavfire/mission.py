"""One fire: dispatch the fleet, plan, deconflict, smooth, validate, and turn it into rows.

The experiment loop (:mod:`uavfire.experiment`) calls :func:`run_mission` for every
fire in time order, with one :class:`Airspace` per run: reservations of earlier
missions stay in force while their UAVs fly and work on station, so missions that
overlap in time share the airspace. Every fire yields rows, also when planning
fails (status and message); nothing is dropped.

Model choices (docs/model.md "Mission"):

- **Feasibility.** A leg must be flyable there and back within the UAV's range
  and endurance (section 5.2.2): ``2 L <= range_m`` and ``T_out + on_station_s +
  T_back <= endurance_s``, where the return flies the outbound path reversed
  (eq. 8-9 with climbs and descents swapped) and ``T_out`` includes waits. A leg
  that fails is ``infeasible`` with the reason. With ``fleet.reserve_returns``
  (the default) the return is reserved in the airspace like the outbound flight,
  deconflicted against every flight planned before it
  (:mod:`uavfire.fleet.returns`); ``back_s`` is then its landing time.
- **Fleet availability.** ``independent``: a fresh fleet for every fire (the
  paper). ``shared``: ``shared_fleet_size`` UAVs at the base; a UAV is busy until
  it is back and ``turnaround_s`` has passed; a fire waits for ``size`` free UAVs
  and the wait (``dispatch_wait_s``) is part of its arrival time.
- **Constraint checks** run on the flown trajectory (the smoothed curve where it
  was kept, else the grid path): altitude band (eq. 11; the vertical take-off
  climb from the pad is exempt), clearance from buildings (eq. 12, on the raw
  grid), pitch (eq. 13; vertical segments exempt) and yaw (eq. 14), plus the
  independent separation check. Violations are counted per mission, never hidden.
"""

from __future__ import annotations

import dataclasses
import math
import time
import traceback
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from uavfire import metrics, schema, validity
from uavfire._numba import njit
from uavfire.fleet import FleetConfig, FleetResult, Reservations, fleet_radius_m, plan_fleet
from uavfire.fleet.plan import flown_violations
from uavfire.grid import VoxelGrid
from uavfire.problem import Status
from uavfire.uav import UAVSpec


@dataclass
class Airspace:
    """What the missions of one run share: the planning grid, reservations and the fleet pool.

    Parameters
    ----------
    grid : VoxelGrid
        The raw grid (buildings 1, no-fly / out of band 2), for validation.
    plan_grid : VoxelGrid
        The grid planners see (inflated by D_min when ``fleet.inflate``).
    base : tuple of int
        The take-off voxel.
    band_m : tuple of float or None
        ``(H_min, H_max)`` of eq. 11, or None (MovingAI maps have no band).
    """

    grid: VoxelGrid
    plan_grid: VoxelGrid
    base: tuple
    fleet: FleetConfig
    uav: UAVSpec
    band_m: tuple | None = None
    #: the legal moves (:mod:`uavfire.motion`; None = the 26 unit moves)
    motion: object = None
    #: top layer of the take-off column (vertical climbs above the base end there)
    takeoff_top_z: int | None = None
    reservations: Reservations | None = None
    #: shared availability: when each UAV of the pool is free again (s)
    free_at_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self):
        self.reservations = Reservations(self.plan_grid, fleet_radius_m(self.plan_grid, self.fleet))
        if self.fleet.availability == "shared":
            n = self.fleet.shared_fleet_size or self.fleet.size
            self.free_at_s = np.zeros(n)

    def fresh(self) -> "Airspace":
        """The same grids and fleet with empty reservations and an idle pool."""
        return Airspace(self.grid, self.plan_grid, self.base, self.fleet, self.uav, self.band_m, self.motion,
                        self.takeoff_top_z)

    def dispatch(self, fire_s: float) -> tuple[float, np.ndarray]:
        """Launch time for a fire reported at ``fire_s`` and the pool UAVs it takes."""
        if self.fleet.availability != "shared":
            return fire_s, np.zeros(0, np.int64)
        pick = np.argsort(self.free_at_s, kind="stable")[: self.fleet.size]
        return max(fire_s, float(self.free_at_s[pick].max())), pick

    def release(self, pick: np.ndarray, back_s: np.ndarray) -> None:
        """Pool UAVs ``pick`` are back at ``back_s`` and ready ``turnaround_s`` later."""
        if len(pick):
            self.free_at_s[pick] = back_s + self.fleet.turnaround_s


def return_leg(points_m: np.ndarray, uav: UAVSpec) -> tuple[float, float]:
    """Length and time of flying a path back to the base (the path reversed, eq. 8-9)."""
    back = np.asarray(points_m)[::-1]
    return metrics.path_length_m(back), float(uav.segment_times_s(back).sum())


def feasibility(out_length_m: float, out_time_s: float, back_length_m: float, back_time_s: float,
                on_station_s: float, uav: UAVSpec) -> str:
    """Why a leg cannot be flown there and back ('' when it can)."""
    length = out_length_m + back_length_m
    if length > uav.range_m:
        return f"round trip {length:.0f} m exceeds range uav.range_m={uav.range_m:.0f}"
    t = out_time_s + on_station_s + back_time_s
    if t > uav.endurance_s:
        return (f"flight {out_time_s:.0f} s + on station {on_station_s:.0f} s + return {back_time_s:.0f} s "
                f"exceeds endurance uav.endurance_s={uav.endurance_s:.0f}")
    return ""


def _takeoff_len(points_m: np.ndarray, vertical: np.ndarray | None = None) -> int:
    """Waypoints of the initial vertical climb above the pad (exempt from the band).

    ``vertical``: :func:`uavfire.validity.vertical_segments` of the points, when known."""
    if vertical is None:
        vertical = validity.vertical_segments(points_m)
    flying = np.flatnonzero(~vertical)
    return int(flying[0]) + 1 if flying.size else len(points_m)


def densify_m(points_m: np.ndarray, step_m: float) -> np.ndarray:
    """The polyline with points inserted so that no piece is longer than ``step_m``."""
    p = np.ascontiguousarray(np.asarray(points_m, dtype=np.float64).reshape(-1, 3))
    if len(p) < 2:
        return p.copy()
    return _densify_kernel(p, float(step_m))


@njit
def _densify_kernel(p, step_m):
    """:func:`densify_m` in two passes (its numpy form built five index arrays per leg).

    Piece ``i`` of length ``L = sqrt((dx^2 + dy^2) + dz^2)`` gets ``k = max(ceil(L / step_m), 1)``
    points ``p[i] + (j / k) (p[i+1] - p[i])``, ``j = 1..k``, after ``p[0]``: the numpy
    version's operations in its order (exact IEEE only; tests/naive_flight.py).
    """
    n = p.shape[0]
    ks = np.empty(n - 1, np.int64)
    total = 1
    for i in range(n - 1):
        dx = p[i + 1, 0] - p[i, 0]
        dy = p[i + 1, 1] - p[i, 1]
        dz = p[i + 1, 2] - p[i, 2]
        k = np.int64(math.ceil(math.sqrt(dx * dx + dy * dy + dz * dz) / step_m))
        ks[i] = max(k, 1)
        total += ks[i]
    out = np.empty((total, 3))
    out[0] = p[0]
    o = 1
    for i in range(n - 1):
        k = ks[i]
        for j in range(1, k + 1):
            t = np.float64(j) / np.float64(k)
            for c in range(3):
                out[o, c] = p[i, c] + t * (p[i + 1, c] - p[i, c])
            o += 1
    return out


def leg_checks(air: Airspace, points_m: np.ndarray) -> dict:
    """Constraint violations of one flown trajectory (eq. 11-14), its worst angles and the first one.

    Clearance (eq. 12) is checked along every segment (points at most a tenth of a
    cell apart), not only at waypoints: a pitch-limited move or an RRT* edge spans
    several cells. ``first`` is the first violation found (altitude, clearance,
    pitch, then yaw) or None.
    """
    p = np.asarray(points_m, dtype=np.float64)
    out = {"altitude": 0, "clearance": 0, "pitch": 0, "yaw": 0}
    found = []
    # the pitch profile and the turns once: the band, the pitch and yaw counts and the
    # worst angles all read them
    profile = validity.pitch_profile(p) if len(p) >= 2 else None
    yaw = validity.yaw_deg(p)
    # the vertical climb from the pad: exempt from the band and from clearance
    k = _takeoff_len(p, None if profile is None else profile[0])
    if air.band_m is not None:
        v = metrics.altitude_violations(p[k:], air.band_m[0], air.band_m[1])
        out["altitude"] = len(v)
        found += [(x.index + k, x) for x in v[:1]]
    dense = densify_m(p[max(k - 1, 0):], air.grid.cell_m / 10.0) if len(p) > k else p[:0]
    v = metrics.clearance_violations(air.grid, dense, air.fleet.d_min_m) if len(dense) else []
    out["clearance"] = len(v)
    if v:  # the segment of the flown polyline that holds the dense point
        seg = np.sqrt((np.diff(p[max(k - 1, 0):], axis=0) ** 2).sum(axis=1))
        cum = np.concatenate([[0.0], np.cumsum(np.maximum(np.ceil(seg / (air.grid.cell_m / 10.0)), 1))])
        found.append((int(np.searchsorted(cum, v[0].index, side="left")) - 1 + max(k - 1, 0), v[0]))
    v = metrics.pitch_violations(p, air.uav.max_pitch_deg, profile=profile) if profile is not None else []
    out["pitch"] = len(v)
    found += [(x.index, x) for x in v[:1]]
    v = metrics.yaw_violations(p, air.uav.max_yaw_deg, yaw=yaw)
    out["yaw"] = len(v)
    found += [(x.index, x) for x in v[:1]]
    keep = None if profile is None else ~profile[0]
    out["max_pitch_deg"] = float(profile[1][keep].max()) if keep is not None and keep.any() else 0.0
    out["max_yaw_deg"] = float(yaw.max()) if yaw.size else 0.0
    out["first"] = found[0] if found else None
    return out


def flyable(air: Airspace) -> bool:
    """Whether the airspace flies a flyable motion model (``pitch_limited``), so that a
    broken constraint is a status. ``grid26`` is the MovingAI validation model: its
    35-45 deg steps are not claimed flyable, and its violations are counted only."""
    return air.motion is not None and air.motion.name == "pitch_limited"


def vertical_part(points_m: np.ndarray, times_s: np.ndarray) -> tuple[float, float]:
    """Length and flight time of the vertical segments of a trajectory (exempt from eq. 13)."""
    p = np.asarray(points_m, dtype=np.float64)
    if len(p) < 2:
        return 0.0, 0.0
    d = np.diff(p, axis=0)
    vert = validity.vertical_segments(p) & (np.abs(d[:, 2]) > 0)
    return float(np.abs(d[vert, 2]).sum()), float(np.diff(np.asarray(times_s, dtype=np.float64))[vert].sum())


def violation_message(uav: int, first) -> str:
    """``pitch (eq. 13) 35.26 deg > limit 30.00 deg at segment 12 of uav 1`` (a leg's first violation)."""
    seg, v = first
    unit = {"altitude": "m", "clearance": "m", "pitch": "deg", "yaw": "deg"}[v.kind]
    rel = "<" if v.kind == "clearance" or (v.kind == "altitude" and v.value < v.limit) else ">"
    what = {"altitude": "altitude (eq. 11)", "clearance": "clearance (eq. 12)", "pitch": "pitch (eq. 13)",
            "yaw": "yaw (eq. 14)"}[v.kind]
    return f"{what} {v.value:.2f} {unit} {rel} limit {v.limit:.2f} {unit} at segment {seg} of uav {uav}"


NAN = float("nan")

#: LegResult attributes whose legs column has another name (docs/results.md "legs");
#: None: not a column (``smoothed`` is the SmoothResult; the column is ``smoothed_used``)
LEG_COLUMN_OF = {"delay_s": "wait_s", "n_waits": "waits", "n_shifts": "altitude_shifts",
                 "n_conflicts": "conflicts", "smoothed_used": "smoothed", "smoothed": None}


def leg_row(lg) -> dict:
    """The legs columns a :class:`~uavfire.fleet.plan.LegResult` holds, taken from its fields."""
    cols = set(schema.columns("legs"))
    values = {}
    for f in dataclasses.fields(lg):
        col = LEG_COLUMN_OF.get(f.name, f.name)
        if col in cols:
            values[col] = getattr(lg, f.name)
    values["goal_x"], values["goal_y"], values["goal_z"] = (int(c) for c in lg.goal)
    values["n_waypoints"] = int(len(lg.path))
    return schema.row("legs", **schema.coerce("legs", values))


def trace_points(trace, trace_s) -> np.ndarray:
    """The entries of an anytime trace that the ``leg_traces`` table keeps.

    Where the best cost first becomes finite and wherever it falls, and the last entry
    (how long the search went on, and its final cost: ``inf`` when it found nothing);
    none for a trace without its clock (``trace_s`` of another length, e.g. APF's walk,
    which is not the cost of a solution). Between two kept entries the best cost is the
    earlier one's, so the thinned trace is the whole step function.
    """
    trace = np.asarray(trace, np.float64)
    if trace.size == 0 or np.asarray(trace_s).shape != trace.shape:
        return np.zeros(0, np.int64)
    prev = np.concatenate([[np.inf], trace[:-1]])
    keep = trace < prev
    keep[-1] = True
    return np.flatnonzero(keep)


def trace_rows(lg, fire_id: int) -> dict[str, np.ndarray] | None:
    """The ``leg_traces`` rows of one leg (without the run keys), as columns of their schema
    dtypes (:data:`TRACE_ROW`; a run makes one frame of all its legs' columns):
    :func:`trace_points` of its trace; None for a leg without one (most planners keep none)."""
    idx = trace_points(lg.trace, lg.trace_s)
    if idx.size == 0:
        return None
    return {"fire_id": np.full(idx.size, int(fire_id), np.int64), "uav": np.full(idx.size, int(lg.uav), np.int64),
            "iteration": (idx + 1).astype(np.int64), "elapsed_s": np.asarray(lg.trace_s, np.float64)[idx],
            "cost_m": np.asarray(lg.trace, np.float64)[idx]}


#: the leg_traces columns a mission provides (the run adds run_id, config_hash and seed)
TRACE_ROW = ["fire_id", "uav", "iteration", "elapsed_s", "cost_m"]


def run_mission(air: Airspace, planner, fire_id: int, fire_s: float, goal, planner_info: dict,
                optimal_m: float = NAN, start=None, traces: list | None = None,
                columns: bool = False) -> tuple[dict, list[dict], pd.DataFrame]:
    """Plan one fire; returns its mission row, one row per UAV and its trajectories.

    ``start`` overrides the airspace's base (MovingAI scenarios start anywhere). With a
    list ``traces``, each leg's anytime cost trace (:func:`trace_rows`; none for a planner
    without one) is appended to it as a dict of columns. ``columns``: the trajectories
    as a dict of columns (:data:`TRAJ_COLUMNS`) rather than a frame (a run of many missions
    builds one frame of them all).
    Never raises for a planning failure or a planner bug: the row's ``status`` and
    ``message`` say what happened.
    """
    t_start = time.perf_counter()
    launch_s, pick = air.dispatch(fire_s)
    goal = tuple(int(c) for c in goal)
    start = air.base if start is None else tuple(int(c) for c in start)
    row = {**schema.row("missions", **planner_info), "fire_id": fire_id, "time_s": fire_s, "launch_s": launch_s,
           "dispatch_wait_s": launch_s - fire_s, "start_x": start[0], "start_y": start[1], "start_z": start[2],
           "goal_x": goal[0], "goal_y": goal[1], "goal_z": goal[2], "n_uav": air.fleet.size, "optimal_m": optimal_m}
    try:
        fr = plan_fleet(air.plan_grid, start, goal, air.uav, air.fleet, planner, t0_s=launch_s,
                        reservations=air.reservations, label=f"fire {fire_id}", motion=air.motion,
                        takeoff_top_z=air.takeoff_top_z)
    except Exception as exc:  # noqa: BLE001 - a failure is a row, never a crash of the run
        row.update(status=str(Status.ERROR), runtime_s=time.perf_counter() - t_start,
                   message=f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=3)}")
        air.release(pick, np.full(len(pick), launch_s))
        return row, [], _empty_traj(columns)
    if traces is not None:
        traces.extend(t for t in (trace_rows(lg, fire_id) for lg in fr.legs) if t is not None)
    legs, back_s, flown_viol = _leg_rows(air, fr)
    air.release(pick, back_s if len(back_s) == len(pick) else np.full(len(pick), launch_s))
    bad = [lg for lg in legs if lg["status"] != "ok"]
    ok = [lg for lg in legs if lg["status"] == "ok"]
    if not legs:  # the fleet could not even be given goals
        row["status"], row["message"] = str(fr.status), fr.message
    elif bad:
        row["status"], row["message"] = bad[0]["status"], f"uav {bad[0]['uav']}: {bad[0]['message']}"
    else:
        row["status"] = "ok"
    row["n_ok"] = len(ok)
    for k in ("iterations", "converge_iter", "conflicts", "waits", "altitude_shifts", "altitude_violations",
              "clearance_violations", "pitch_violations", "yaw_violations"):
        row[k] = int(sum(lg[k] for lg in legs))
    for k in ("plan_runtime_s", "deconflict_runtime_s", "wait_s"):
        row[k] = float(sum(lg[k] for lg in legs))
    row["separation_violations"] = len(flown_viol)
    if ok:
        for k in ("max_pitch_deg", "max_yaw_deg", "grid_max_pitch_deg", "grid_max_yaw_deg"):
            row[k] = float(max(lg[k] for lg in ok))
    if row["status"] == "ok":
        row["length_m"] = float(sum(lg["length_m"] for lg in ok))  # C1, eq. 7
        row["arrival_s"] = float(max(lg["arrival_s"] for lg in ok))  # C2, eq. 10
        row["smoothed_length_m"] = float(sum(lg["smoothed_length_m"] for lg in ok))
        row["smoothed_arrival_s"] = float(max(lg["smoothed_arrival_s"] for lg in ok))
    row["runtime_s"] = time.perf_counter() - t_start
    traj = fr.trajectory_columns(air.plan_grid, air.uav, uavs={lg["uav"] for lg in ok})
    traj = {"fire_id": np.full(len(traj["t_s"]), int(fire_id), np.int64), **traj}
    if not columns:
        traj = schema.frame("trajectories", traj, only=TRAJ_COLUMNS)
    # the fire's id last: a leg row's own default (0) must not override it
    return row, [{**lg, "fire_id": fire_id} for lg in legs], traj


def _checks_memo(air: Airspace) -> "callable":
    """``checks(lg, smoothed)``: :func:`leg_checks` of a leg's curve or grid path, each worked
    out once (choosing what flies and writing its row read the same checks)."""
    memo: dict = {}

    def checks(lg, smoothed: bool) -> dict:
        key = (id(lg), smoothed)
        if key not in memo:
            pts = lg.smoothed.points_m if smoothed else _grid_trajectory(air, lg, memo)[1]
            memo[key] = leg_checks(air, pts)
        return memo[key]

    checks.memo = memo  # _leg_rows reads the grid trajectories worked out here
    return checks


def _grid_trajectory(air: Airspace, lg, memo: dict):
    """``lg.trajectory`` of the grid path, worked out once per leg (``memo`` keyed by its id)."""
    key = (id(lg), "grid")
    if key not in memo:
        memo[key] = lg.trajectory(air.plan_grid, air.uav)
    return memo[key]


def _choose_flown(air: Airspace, fr: FleetResult, checks) -> list:
    """Fix what each ok leg flies; returns the separation check of the result.

    A smoothed curve that breaks a limit (eq. 11-14) its grid path keeps is not flown: the
    grid path is. That choice comes after the fleet's own separation check, so the fleet
    is checked again on what it now flies, and while a flown curve is one of a violating
    pair, the lowest-priority such curve gives way to its grid path too (if that keeps the
    limits), as :func:`uavfire.fleet.plan._smooth_fleet` does. What is left is reported.
    """
    grid, uav = air.plan_grid, air.uav
    ok = [lg for lg in fr.legs if lg.ok]
    changed = False
    for lg in ok:
        if lg.smoothed is not None and lg.smoothed_used:
            if checks(lg, True)["first"] is not None:
                if checks(lg, False)["first"] is None:
                    lg.smoothed_used = False  # the trajectories table then holds the grid path too
                    changed = True
    viol = fr.smoothed_violations if air.fleet.smooth else fr.violations
    if not changed:
        return viol
    while True:
        viol = flown_violations(fr.legs, grid, uav, air.fleet)
        pairs = {u for v in viol for u in (v.uav_a, v.uav_b) if u >= 0}
        curves = [lg for lg in ok if lg.uav in pairs and lg.smoothed_used]
        if not viol or not curves:
            return viol
        last = curves[-1]
        if checks(last, False)["first"] is not None:
            return viol  # its grid path breaks a limit: the violation stands (a status)
        last.smoothed_used = False


def _leg_rows(air: Airspace, fr: FleetResult) -> tuple[list[dict], np.ndarray, list]:
    """Rows of the legs (with feasibility and checks), when each UAV is back at the base,
    and the separation check of what the fleet flies (:func:`_choose_flown`)."""
    checks_of = _checks_memo(air)
    viol = _choose_flown(air, fr, checks_of)
    rows, back = [], []
    for lg in fr.legs:
        r = leg_row(lg)
        if lg.ok:
            t_grid, p_grid = _grid_trajectory(air, lg, checks_of.memo)
            t_fly, p_fly = t_grid, p_grid
            if lg.smoothed is not None:
                r["smoothed"] = bool(lg.smoothed_used)
                r["grid_max_pitch_deg"] = lg.smoothed.before.max_pitch_deg
                r["grid_max_yaw_deg"] = lg.smoothed.before.max_yaw_deg
                if lg.smoothed_used:
                    t_fly, p_fly = lg.smoothed.times_s, lg.smoothed.points_m
            checks = checks_of(lg, p_fly is not p_grid)
            if lg.smoothed is None:
                r["grid_max_pitch_deg"], r["grid_max_yaw_deg"] = checks["max_pitch_deg"], checks["max_yaw_deg"]
            r.update({f"{k}_violations": checks[k] for k in ("altitude", "clearance", "pitch", "yaw")})
            r["max_pitch_deg"], r["max_yaw_deg"] = checks["max_pitch_deg"], checks["max_yaw_deg"]
            r["smoothed_length_m"] = metrics.path_length_m(p_fly)
            r["smoothed_arrival_s"] = float(t_fly[-1])
            # the exempt vertical segments (take-off column, final column), reported apart
            r["vertical_m"], r["vertical_s"] = vertical_part(p_fly, t_fly)
            back_m, back_t = return_leg(p_grid, air.uav)
            r["back_s"] = float(t_fly[-1]) + air.fleet.on_station_s + back_t
            if lg.back is not None:  # the reserved return: its waits and shifts included
                t_back, p_back = lg.back.trajectory(air.plan_grid, air.uav)
                back_m, back_t = metrics.path_length_m(p_back), float(t_back[-1] - lg.depart_s)
                r["back_s"] = float(t_back[-1])
            r["return_length_m"], r["return_s"] = back_m, back_t
            why = feasibility(lg.length_m, float(t_fly[-1]) - lg.takeoff_s, back_m, back_t,
                              air.fleet.on_station_s, air.uav)
            sep = [v for v in viol if lg.uav in (v.uav_a, v.uav_b)]
            if checks["first"] is not None and flyable(air):  # what is flown breaks eq. 11-14: a status
                r["status"], r["message"] = str(Status.CONSTRAINT_VIOLATION), violation_message(lg.uav, checks["first"])
            elif sep:  # eq. 12 between UAVs, on what is flown
                v = sep[0]
                r["status"] = str(Status.CONSTRAINT_VIOLATION)
                r["message"] = (f"separation (eq. 12) {v.value_m:.2f} m < D_min {v.limit_m:.2f} m between uav "
                                f"{v.uav_a} and uav {v.uav_b} at t={v.t_s:.1f} s" if v.kind == "separation" else
                                f"obstacle: uav {v.uav_a} flies through a non-free voxel at t={v.t_s:.1f} s")
            elif why:
                r["status"], r["message"] = str(Status.INFEASIBLE), why
        back.append(r["back_s"] if np.isfinite(r["back_s"]) else lg.ready_s)
        rows.append(r)
    return rows, np.asarray(back, dtype=np.float64), viol


#: the trajectories columns a mission provides (the run adds run_id, config_hash and seed)
TRAJ_COLUMNS = ["fire_id", "uav", "smoothed", "t_s", "x_m", "y_m", "z_m"]


def _empty_traj(columns: bool = False):
    if columns:
        return {c: np.zeros(0, {"fire_id": np.int64, "uav": np.int64, "smoothed": np.bool_}.get(c, np.float64))
                for c in TRAJ_COLUMNS}
    return schema.frame("trajectories", only=TRAJ_COLUMNS)
