"""Plan, deconflict and smooth the fleet of one fire: :func:`plan_fleet`."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from uavfire.errors import ConfigError
from uavfire.grid import VoxelGrid
from uavfire import schema
from uavfire.metrics import flight_time_s, path_length_m
from uavfire.planners.common import KernelCode
from uavfire.problem import Problem, Status
from uavfire.smoothing import SmoothResult, smooth_path
from uavfire.uav import UAVSpec
from uavfire.fleet.check import SeparationViolation, check_separation
from uavfire.fleet.config import FleetConfig
from uavfire.fleet.deconflict import ResolveStats, TimedPath, resolve_conflicts
from uavfire.fleet.goals import assign_goals, check_goals
from uavfire.fleet.reservations import Reservations, required_radius_m
from uavfire.fleet.returns import exit_s, plan_returns, returns_reserved, sortie


@dataclass
class LegResult:
    """One UAV's flight to the fire.

    Attributes
    ----------
    uav : int
        Number within the fleet (0 planned first: priority order).
    role : str
    owner : int
        Its owner id in the reservations.
    status : Status
    message : str
    goal : tuple of int
    path : ndarray of int64 (n, 3)
        Final voxel waypoints (after altitude shifts); empty unless ok.
    wait_s : ndarray (n,)
        Wait before leaving each waypoint; ``[0]`` is the ground hold.
    times_s : ndarray (n,)
        Arrival time at each waypoint (``[0]`` = take-off).
    ready_s, takeoff_s, arrival_s : float
        Launch time, actual take-off (after any ground hold), arrival at the goal.
    length_m, duration_s : float
        Eq. 6 length and eq. 8 flight time *without* delays of the final grid path.
    delay_s : float
        Total waits (ground hold + hover): eq. 8's ``t``.
    n_waits, n_shifts, shift_layers, n_conflicts, rounds : int
        Resolve-after bookkeeping (zero for SIPP except ``n_waits``: its hover
        waypoints).
    initial_length_m, initial_arrival_s : float
        The planner's path before deconfliction (its conflict-free arrival).
    plan_runtime_s, deconflict_runtime_s : float
        Initial planner / resolution (or SIPP search) wall time.
    iterations : int
        Planner expansions (or SIPP expansions).
    converge_iter : int
        The planner's iteration of convergence (``iterations`` for A* variants and SIPP).
    smoothed : SmoothResult or None
    smoothed_used : bool
        Whether the smoothed curve is the flown trajectory (False when it broke
        separation and the grid path was kept).
    timed : TimedPath or None
        The final grid flight (waypoints + waits), unless the leg failed.
    back : TimedPath or None
        The reserved return flight (:mod:`uavfire.fleet.returns`), None when returns
        are not reserved (``fleet.reserve_returns`` off, or held on station for good).
    back_stats : ResolveStats or None
        Its conflict resolution.
    depart_s : float
        When the return leaves the station.
    trace, trace_s : ndarray
        The planner's anytime trace of this leg (best cost in m, and wall time since the
        query began, after each iteration; ``PlanResult.trace`` / ``trace_s``), empty
        for a planner that keeps none (and for SIPP).
    """

    uav: int
    role: str
    owner: int
    status: Status
    message: str = ""
    goal: tuple = ()
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.int64))
    wait_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ready_s: float = float("nan")
    takeoff_s: float = float("nan")
    arrival_s: float = float("nan")
    length_m: float = float("nan")
    duration_s: float = float("nan")
    delay_s: float = 0.0
    n_waits: int = 0
    n_shifts: int = 0
    shift_layers: int = 0
    n_conflicts: int = 0
    rounds: int = 0
    initial_length_m: float = float("nan")
    initial_arrival_s: float = float("nan")
    plan_runtime_s: float = 0.0
    deconflict_runtime_s: float = 0.0
    iterations: int = 0
    converge_iter: int = 0
    smoothed: SmoothResult | None = None
    smoothed_used: bool = False
    timed: TimedPath | None = None
    back: TimedPath | None = None
    back_stats: ResolveStats | None = None
    depart_s: float = float("nan")
    trace: np.ndarray = field(default_factory=lambda: np.zeros(0))
    trace_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def ok(self) -> bool:
        return self.status is Status.OK

    def trajectory(self, grid: VoxelGrid, uav: UAVSpec, smoothed: bool = False):
        """``(t_s, points_m)`` of the grid path (hover waits as repeated points) or
        of the smoothed curve; None unless ok (or when no smoothed curve exists)."""
        if not self.ok:
            return None
        if smoothed:
            return None if self.smoothed is None else (self.smoothed.times_s, self.smoothed.points_m)
        return self.timed.trajectory(grid, uav)


@dataclass
class FleetResult:
    """The fleet of one fire.

    Attributes
    ----------
    status : Status
        ``ok`` when every leg is ok, else the first failing leg's status.
    message : str
    method : str
        ``resolve`` or ``sipp``.
    legs : list of LegResult
    goals : ndarray (N, 3)
    reservations : Reservations
        The input table (or a new one) with every ok leg's tube added.
    violations : list of SeparationViolation
        Independent check of the grid trajectories (empty unless there is a bug).
    smoothed_violations : list of SeparationViolation
        The same check on the flown trajectories (smoothed where used).
    length_m : float
        C1 (eq. 7) over ok legs, grid paths.
    arrival_s : float
        C2 (eq. 10): the last arrival (NaN unless ok).
    runtime_s : float
        Wall time of the whole call.
    """

    status: Status
    message: str
    method: str
    legs: list
    goals: np.ndarray
    reservations: Reservations
    violations: list = field(default_factory=list)
    smoothed_violations: list = field(default_factory=list)
    length_m: float = float("nan")
    arrival_s: float = float("nan")
    runtime_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status is Status.OK

    def trajectories_frame(self, grid: VoxelGrid, uav: UAVSpec) -> pd.DataFrame:
        """Rows ``uav, smoothed, t_s, x_m, y_m, z_m`` (docs/results.md "trajectories").

        ``smoothed=True`` rows are the *flown* trajectory after smoothing (the grid
        path where smoothing was rejected), so checking them checks what flies. Both
        end with the reserved return flight when there is one (it lands at the base).
        """
        return schema.frame("trajectories", self.trajectory_columns(grid, uav), only=TRAJECTORY_COLUMNS)

    def trajectory_columns(self, grid: VoxelGrid, uav: UAVSpec, uavs=None) -> dict[str, np.ndarray]:
        """:meth:`trajectories_frame`'s columns as arrays of their schema dtypes (a run
        concatenates its missions' columns into one frame); ``uavs``: only these UAVs' legs."""
        cols: dict[str, list] = {c: [] for c in TRAJECTORY_COLUMNS}
        for leg in self.legs:
            if not leg.ok or (uavs is not None and leg.uav not in uavs):
                continue
            flown = [(False, sortie(leg, grid, uav))]
            if leg.smoothed is not None:
                flown.append((True, sortie(leg, grid, uav, smoothed=leg.smoothed_used)))
            for sm, (t, p) in flown:
                p = np.asarray(p, np.float64).reshape(-1, 3)
                cols["uav"].append(np.full(len(t), leg.uav, np.int64))
                cols["smoothed"].append(np.full(len(t), sm))
                cols["t_s"].append(np.asarray(t, np.float64))
                for k, c in enumerate(("x_m", "y_m", "z_m")):
                    cols[c].append(p[:, k])
        empty = {"uav": np.int64, "smoothed": np.bool_}
        return {c: np.concatenate(v) if v else np.zeros(0, empty.get(c, np.float64)) for c, v in cols.items()}


#: the columns :meth:`FleetResult.trajectory_columns` gives (dtypes from uavfire.schema.TRAJECTORIES)
TRAJECTORY_COLUMNS = ["uav", "smoothed", "t_s", "x_m", "y_m", "z_m"]


def _validate(grid, base, uav, cfg, t0_s, reservations, radius_m):
    if not isinstance(cfg, FleetConfig):
        raise ConfigError(f"fleet_cfg={cfg!r} is not allowed; must be a uavfire.fleet.FleetConfig")
    if not (np.isfinite(t0_s) and t0_s >= 0):
        raise ConfigError(f"t0_s={t0_s!r} is not allowed; the fire's launch time must be >= 0")
    base = tuple(int(c) for c in base)
    if not grid.is_free(base):
        raise ConfigError(f"base_voxel={base} is not allowed; must be a free voxel inside the grid")
    if reservations is not None:
        if reservations.grid is not grid and reservations.grid.shape != grid.shape:
            raise ConfigError("reservations is not allowed; it belongs to a grid of another shape")
        if reservations.radius_m < radius_m - 1e-9:
            raise ConfigError(
                f"reservations.radius_m={reservations.radius_m} is not allowed; fleet.d_min_m={cfg.d_min_m} "
                f"needs >= {radius_m:.3f} (uavfire.fleet.required_radius_m)"
            )
    return base


def fleet_radius_m(grid: VoxelGrid, cfg: FleetConfig) -> float:
    """Reservation radius a fleet with this config needs (smoothed curves included)."""
    return required_radius_m(cfg.d_min_m, grid.cell_m, cfg.smooth_spacing_m if cfg.smooth else None)


def plan_fleet(grid: VoxelGrid, base_voxel, goal_voxel, uav: UAVSpec, fleet_cfg: FleetConfig, planner,
               t0_s: float = 0.0, reservations: Reservations | None = None, label: str = "", motion=None,
               takeoff_top_z: int | None = None) -> FleetResult:
    """Plan the fleet of one fire: goals, prioritised deconfliction, smoothing, checks.

    Parameters
    ----------
    grid : VoxelGrid
    base_voxel : tuple of int
        Take-off voxel shared by every UAV (launches are staggered:
        ``fleet_cfg.launch_interval_s`` or ``launch_times_s``).
    goal_voxel : tuple of int, or array (N, 3)
        The fire's stand-off voxel (UAV 0's goal; the others get distinct
        stand-off voxels around it, :func:`~uavfire.fleet.goals.assign_goals`), or one
        explicit goal per UAV (distinct, else :class:`~uavfire.config.ConfigError`).
    uav : UAVSpec
        Speeds (eq. 9) and pitch / yaw limits, shared by the fleet.
    fleet_cfg : FleetConfig
    planner : object with ``plan(Problem) -> PlanResult``
        Gives each UAV's initial grid path (``method=resolve``); it receives the
        reservations in ``Problem.reservations`` and may ignore them. Not called
        with ``method=sipp``, which searches space-time itself.
    t0_s : float
        When the fire is reported; UAV ``k`` is ready at ``t0_s + offset_k``.
    reservations : Reservations, optional
        Flights planned earlier (other fires); updated in place and returned. Its
        radius must be at least :func:`fleet_radius_m`. None: a fresh table.
    label : str
        Prefix of the owner labels (e.g. ``"fire 3"``).
    motion : MoveSet, optional
        The legal moves (:mod:`uavfire.motion`); None: the 26 unit moves.
    takeoff_top_z : int, optional
        Top layer of the take-off column above the base (vertical climbs end there).

    Returns
    -------
    FleetResult
        Never raises for a planning failure: an unresolvable conflict is a leg
        with status ``infeasible`` and a message; a failed initial plan keeps the
        planner's status. UAVs are planned in index order (priority); a failed
        leg reserves nothing and the others are still planned.

    Raises
    ------
    ConfigError
        Bad input, naming the key: ``t0_s < 0``, a blocked base, explicit goals
        that repeat, ``reservations`` of too small a radius.

    Notes
    -----
    Sections 2.2, 4.2, 4.3 and eq. 6-14; docs/fleet.md has every rule and limit.
    """
    t_start = time.perf_counter()
    radius = fleet_radius_m(grid, fleet_cfg)
    base = _validate(grid, base_voxel, uav, fleet_cfg, float(t0_s), reservations, radius)
    res = reservations if reservations is not None else Reservations(grid, radius)
    n = fleet_cfg.size
    gv = np.asarray(goal_voxel, dtype=np.int64)
    msg = ""
    if gv.ndim == 2:
        if len(gv) != n:
            raise ConfigError(f"goal_voxel has {len(gv)} goals, which is not allowed; fleet.size={n} needs one per UAV")
        goals = check_goals(grid, gv, base)
    else:
        try:
            goals = assign_goals(grid, gv, n, min_sep_m=2 * res.radius_m + grid.cell_m, d_min_m=fleet_cfg.d_min_m,
                                 base=base)
        except ConfigError as exc:
            if not grid.is_free(tuple(int(c) for c in gv.reshape(-1)[:3])):
                raise
            return FleetResult(Status.INFEASIBLE, str(exc), fleet_cfg.method, [], np.zeros((0, 3), np.int64), res,
                               runtime_s=time.perf_counter() - t_start)
    offsets = fleet_cfg.launch_offsets_s()
    returns = returns_reserved(fleet_cfg)
    legs: list[LegResult] = []
    for k in range(n):
        owner = res.new_owner(f"{label} uav {k}".strip())
        leg = LegResult(uav=k, role=fleet_cfg.role(k), owner=owner, status=Status.OK,
                        goal=tuple(int(c) for c in goals[k]), ready_s=float(t0_s) + offsets[k])
        if fleet_cfg.method == "sipp":
            flight = _sipp_leg(leg, grid, base, uav, res, fleet_cfg, motion, takeoff_top_z)
        else:
            # the fleet's last arrival so far: eq. 16's time term is measured against it (eq. 10)
            last = max((lg.arrival_s for lg in legs if lg.ok), default=-np.inf)
            flight = _resolve_leg(leg, grid, base, uav, res, fleet_cfg, planner, last, motion, takeoff_top_z)
        legs.append(leg)
        if flight is not None:
            _fill_leg(leg, *flight, grid, uav)
            _reserve_leg(leg, grid, uav, res, fleet_cfg, returns)

    ok_legs = [lg for lg in legs if lg.ok]
    grid_trajs = [lg.trajectory(grid, uav) for lg in ok_legs]
    violations = _renumber(check_separation(grid_trajs, fleet_cfg.d_min_m, grid), ok_legs)
    smoothed_violations = list(violations)
    if fleet_cfg.smooth and ok_legs:
        smoothed_violations = _smooth_fleet(ok_legs, grid, uav, fleet_cfg, res)
    if returns and ok_legs:
        violations, smoothed_violations = _fly_returns(ok_legs, grid, uav, fleet_cfg, res, motion)
        ok_legs = [lg for lg in legs if lg.ok]
    bad = [lg for lg in legs if not lg.ok]
    status = Status.OK if not bad else bad[0].status
    if bad:
        msg = f"uav {bad[0].uav}: {bad[0].message}"
    return FleetResult(
        status=status, message=msg, method=fleet_cfg.method, legs=legs, goals=goals, reservations=res,
        violations=violations, smoothed_violations=smoothed_violations,
        length_m=float(sum(lg.length_m for lg in ok_legs)) if ok_legs else float("nan"),
        arrival_s=float(max(lg.arrival_s for lg in legs)) if not bad else float("nan"),
        runtime_s=time.perf_counter() - t_start,
    )


def _sipp_leg(leg: LegResult, grid, base, uav, res: Reservations, cfg: FleetConfig, motion,
              takeoff_top_z) -> tuple[TimedPath, ResolveStats] | None:
    """SIPP's earliest conflict-free flight of ``leg`` (:func:`~uavfire.fleet.sipp.sipp_plan`).

    Returns the flight and its waits, or None with the leg's status and message set
    (budget exhausted: ``timeout``; no flight, or one that waits longer than
    ``fleet.max_wait_s``: ``infeasible``).
    """
    # imported here, not at the top: a resolve run never loads SIPP's module (its dispatchers cost
    # 15-25 ms to build, the cold start to the first plan: docs/benchmarks.md)
    from uavfire.fleet.sipp import sipp_plan

    code, exp, tp, rt = sipp_plan(grid, base, leg.goal, uav, res, leg.owner, leg.ready_s, cfg.sipp_max_expansions,
                                  motion=motion, takeoff_top_z=takeoff_top_z)
    leg.iterations = leg.converge_iter = exp
    leg.deconflict_runtime_s = rt
    if code == KernelCode.BUDGET:
        leg.status = Status.TIMEOUT
        leg.message = f"SIPP expansion budget fleet.sipp_max_expansions={cfg.sipp_max_expansions} exhausted"
        return None
    if code != KernelCode.OK:
        leg.status = Status.INFEASIBLE
        leg.message = f"no conflict-free flight from {base} to {leg.goal} exists against the reservations"
        return None
    if tp.total_wait_s > cfg.max_wait_s:  # the same wait budget as resolve-after
        leg.status = Status.INFEASIBLE
        leg.message = (f"SIPP's earliest conflict-free flight waits {tp.total_wait_s:.1f} s, more than "
                       f"fleet.max_wait_s={cfg.max_wait_s}")
        return None
    return tp, ResolveStats(n_waits=int((tp.wait_s[1:-1] > 0).sum()), wait_s=tp.total_wait_s)


def _resolve_leg(leg: LegResult, grid, base, uav, res: Reservations, cfg: FleetConfig, planner, last_arrival_s: float,
                 motion, takeoff_top_z) -> tuple[TimedPath, ResolveStats] | None:
    """The planner's path of ``leg``, then resolve-after (:func:`~uavfire.fleet.deconflict.resolve_conflicts`).

    ``last_arrival_s`` is the fleet's last arrival so far (eq. 16's time term is
    measured against it). Returns the flight and what resolution did, or None with
    the leg's status and message set (the planner's failure, or ``infeasible``).
    """
    pr = planner.plan(Problem(grid, base, leg.goal, uav, reservations=res, t0_s=leg.ready_s, motion=motion,
                              takeoff_top_z=takeoff_top_z, fleet_last_arrival_s=last_arrival_s))
    leg.plan_runtime_s = pr.runtime_s
    leg.iterations = pr.iterations
    leg.converge_iter = pr.converge_iter
    leg.trace, leg.trace_s = pr.trace, pr.trace_s
    if not pr.ok:
        leg.status, leg.message = pr.status, pr.message
        return None
    leg.initial_length_m = pr.length_m
    leg.initial_arrival_s = float(pr.times_s[-1])
    t1 = time.perf_counter()
    tp, st, ok, why = resolve_conflicts(grid, uav, res, leg.owner, pr.path, leg.ready_s, cfg.max_rounds,
                                        cfg.max_shift_layers, cfg.max_wait_s, motion=motion,
                                        takeoff_top_z=takeoff_top_z)
    leg.deconflict_runtime_s = time.perf_counter() - t1
    if not ok:
        leg.status, leg.message = Status.INFEASIBLE, why
        leg.n_conflicts, leg.rounds = st.n_conflicts, st.rounds
        return None
    return tp, st


def _reserve_leg(leg: LegResult, grid, uav, res: Reservations, cfg: FleetConfig, returns: bool) -> None:
    """Reserve the flight of an ok leg, and its station while the UAV works there.

    The station stays reserved for ``fleet.on_station_s`` after arrival, and with
    returns until the return has left it (:func:`~uavfire.fleet.returns.exit_s`).
    """
    t_res = time.perf_counter()
    t_traj, p_traj = leg.timed.trajectory(grid, uav)
    hold_end = leg.arrival_s + cfg.on_station_s
    if returns:
        hold_end += exit_s(leg.timed.vox, grid, uav, res.radius_m)
    res.insert(p_traj, t_traj, leg.owner, hold_end_s=hold_end)
    leg.deconflict_runtime_s += time.perf_counter() - t_res


def _fill_leg(leg: LegResult, tp: TimedPath, st: ResolveStats, grid, uav) -> None:
    pts = tp.points_m(grid)
    leg.timed = tp
    leg.path = tp.vox
    leg.wait_s = tp.wait_s
    leg.times_s = tp.arrival_times_s(grid, uav)
    leg.takeoff_s = tp.takeoff_s()
    leg.arrival_s = float(leg.times_s[-1])
    leg.length_m = path_length_m(pts)
    leg.duration_s = flight_time_s(pts, uav)
    leg.delay_s = tp.total_wait_s
    leg.n_waits, leg.n_shifts, leg.shift_layers = st.n_waits, st.n_shifts, st.shift_layers
    leg.n_conflicts, leg.rounds = st.n_conflicts, st.rounds


def _fly_returns(legs: list, grid, uav, cfg: FleetConfig, res: Reservations, motion) -> tuple[list, list]:
    """Reserve the ok legs' returns (:func:`~uavfire.fleet.returns.plan_returns`) and check whole sorties.

    A leg whose return cannot be deconflicted becomes ``infeasible``. Returns the
    independent check of the grid and of the flown sorties (each UAV out of the
    airspace once landed).
    """
    t1 = time.perf_counter()
    failed = plan_returns(legs, grid, uav, cfg, res, motion)
    share = (time.perf_counter() - t1) / len(legs)  # the fleet's return planning, split over its legs
    for lg in legs:
        lg.deconflict_runtime_s += share
        if lg.uav in failed:
            lg.status, lg.message = Status.INFEASIBLE, failed[lg.uav]
    ok_legs = [lg for lg in legs if lg.ok]
    out = []
    for smoothed in (False, True):
        trajs = [sortie(lg, grid, uav, smoothed=smoothed and lg.smoothed_used) for lg in ok_legs]
        out.append(_renumber(check_separation(trajs, cfg.d_min_m, grid, hold_s=0.0), ok_legs))
    return out[0], out[1]


def flown_violations(legs: list, grid, uav, cfg: FleetConfig) -> list:
    """The independent separation check of what the fleet's ok legs fly now (each leg's
    ``smoothed_used`` says curve or grid path), as :func:`plan_fleet` checks it: whole
    sorties when returns are reserved, the outbound flights on station for good otherwise.

    For a caller that changes a leg's choice after planning (a curve that breaks a
    pitch, yaw or clearance limit its grid path keeps flies that path, :mod:`uavfire.mission`).
    """
    ok_legs = [lg for lg in legs if lg.ok]
    if returns_reserved(cfg):
        trajs = [sortie(lg, grid, uav, smoothed=lg.smoothed_used) for lg in ok_legs]
        return _renumber(check_separation(trajs, cfg.d_min_m, grid, hold_s=0.0), ok_legs)
    trajs = [lg.trajectory(grid, uav, smoothed=lg.smoothed_used) for lg in ok_legs]
    return _renumber(check_separation(trajs, cfg.d_min_m, grid), ok_legs)


def _renumber(viol: list, legs: list) -> list:
    """Map checker indices (position among ok legs) back to UAV numbers."""
    out = []
    for v in viol:
        a = legs[v.uav_a].uav
        b = legs[v.uav_b].uav if v.uav_b >= 0 else -1
        out.append(SeparationViolation(v.kind, a, b, v.t_s, v.value_m, v.limit_m, v.x_m, v.y_m, v.z_m, v.n_samples))
    return out


def _smooth_fleet(legs: list, grid, uav, cfg: FleetConfig, res: Reservations) -> list:
    """Smooth every ok leg; keep a curve only if it stays separated (docs/fleet.md).

    A curve is retimed, so it may reach a place earlier or later than its grid
    path did. It is kept only if (a) it is conflict-free against flights *outside*
    this fleet (the reservations' rule, sound for curves thanks to the radius
    slack of :func:`fleet_radius_m`) and (b) the fleet's flown trajectories pass
    the independent check; otherwise the lowest-priority offender flies its grid
    path, until the check passes (all-grid always does). Kept curves are then
    reserved too (with returns, on station until the return has left, as the
    grid path). Returns the final check of the flown trajectories.
    """
    owners = [lg.owner for lg in legs]
    lo, hi = min(owners), max(owners)
    for lg in legs:
        lg.smoothed = smooth_path(grid, lg.path, uav, lg.wait_s, lg.ready_s, cfg.smooth_spacing_m)
        t, p = lg.smoothed.times_s, lg.smoothed.points_m
        pv = res.padded_of_points(p)
        tt = np.append(t, np.inf)
        pv = np.append(pv, pv[-1])
        lg.smoothed_used = res.first_conflict(pv, tt, ignore=(lo, hi), sampled=True) is None
    while True:
        trajs = [lg.trajectory(grid, uav, smoothed=lg.smoothed_used) for lg in legs]
        viol = check_separation(trajs, cfg.d_min_m, grid)
        offenders = sorted({i for v in viol for i in (v.uav_a, v.uav_b) if i >= 0 and legs[i].smoothed_used})
        if not viol or not offenders:
            break
        legs[offenders[-1]].smoothed_used = False
    for lg in legs:
        if lg.smoothed_used:
            end = float(lg.smoothed.times_s[-1]) + cfg.on_station_s
            if returns_reserved(cfg):
                end = max(lg.arrival_s, float(lg.smoothed.times_s[-1])) + cfg.on_station_s + \
                    exit_s(lg.path, grid, uav, res.radius_m)
            res.insert(lg.smoothed.points_m, lg.smoothed.times_s, lg.owner, hold_end_s=end)
    return _renumber(viol, legs)
