"""One experiment: a planner over the missions of one scenario source and a range of seeds.

Each seed is its own *run* (its own files and manifest in the results store),
identified by the hash of the resolved config with ``seed`` set to that seed and
``reps = 1``; a run already in the store is skipped, so an interrupted experiment
or sweep resumes where it stopped.

Scenario sources:

- a city (``city=small|dual|large``): the Monte Carlo city of (city type, seed) and
  its 7-day fire stream (:mod:`uavfire.city`, :mod:`uavfire.fire`); each fire is a
  flight from the base to the fire's stand-off voxel.
- a MovingAI map (``map=PATH``): ``missions`` scenarios drawn per seed; the rows'
  ``city`` is ``map-<file stem>``, never a city name.

The scenario stream depends only on (source, seed), never on the planner (common
random numbers): every planner sees the same missions.

Each fire is one mission (:mod:`uavfire.mission`): the fleet is dispatched from the
base, planned, deconflicted, smoothed and validated. The missions of a run share
one :class:`~uavfire.mission.Airspace` (reservations and, for ``shared``
availability, the fleet pool), in time order.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from uavfire import schema
from uavfire.config import Config
from uavfire.errors import ConfigError, check
from uavfire.log import Progress
from uavfire.mission import TRACE_ROW, TRAJ_COLUMNS, Airspace, run_mission
from uavfire.resources import peak_rss_mb, process_age_s, reset_peak_rss, rss_mb
from uavfire.results import ResultStore, config_hash, experiment_hash

log = logging.getLogger(__name__)


#: the missions columns that describe the fire (uavfire.fire.events), and their values on a MovingAI map
FIRE_COLUMNS = ("building_id", "building_type", "building_height_m", "fire_class", "fire_height_m", "goal_kind")
NO_FIRE = {"building_id": -1, "building_type": "", "building_height_m": float("nan"), "fire_class": "",
           "fire_height_m": float("nan"), "goal_kind": ""}


@dataclass(frozen=True)
class Mission:
    """One flight to plan: from ``start`` to ``goal`` (voxels), dispatched at ``time_s``.

    ``fire`` holds the :data:`FIRE_COLUMNS` of its mission row (the burning building,
    the fire's class and height, the kind of goal).
    """

    fire_id: int
    time_s: float
    start: tuple
    goal: tuple
    optimal_m: float = float("nan")
    fire: dict = field(default_factory=lambda: dict(NO_FIRE))


@dataclass
class Scenario:
    """What one seed of a scenario source provides."""

    label: str
    grid: object
    missions: list
    buildings: pd.DataFrame | None = None
    city_id: str = ""
    #: take-off voxel of a city (MovingAI missions carry their own starts)
    base: tuple = (0, 0, 0)
    #: (H_min, H_max) and its voxel layers (eq. 11); None on a MovingAI map
    band_m: tuple | None = None
    band_z: tuple | None = None
    #: missions fly in one airspace (fires of a city) or each alone (benchmark queries)
    shared_airspace: bool = True


def map_label(path) -> str:
    return f"map-{Path(path).stem}"


def map_scenario(cfg: Config, seed: int) -> Scenario:
    """``cfg.missions`` MovingAI scenarios drawn by ``seed`` (without replacement)."""
    from uavfire.io.movingai import read_benchmark

    map_path = Path(cfg.map)
    scen = cfg.scen or str(map_path) + (".3dscen" if map_path.suffix == ".3dmap" else ".scen")
    grid, scenarios = read_benchmark(map_path, scen)
    rng = np.random.default_rng([seed, 0x4D4150])  # "MAP": a stream of its own
    k = min(cfg.missions, len(scenarios))
    picks = np.sort(rng.choice(len(scenarios), size=k, replace=False))
    missions = [Mission(int(i), 0.0, scenarios[i].start, scenarios[i].goal, scenarios[i].optimal * grid.cell_m)
                for i in picks]
    return Scenario(map_label(map_path), grid, missions, base=missions[0].start if missions else (0, 0, 0),
                    shared_airspace=False)


def city_scenario(cfg: Config, seed: int) -> Scenario:
    """The Monte Carlo city of (city type, seed) and its fires over ``cfg.days``."""
    from uavfire.city import build_city
    from uavfire.fire import sample_fires

    city = build_city(cfg.city, seed)
    fires = sample_fires(city, cfg.fire, seed, cfg.days)
    missions = [
        Mission(int(f.fire_id), float(f.time_s), tuple(city.base_voxel), (int(f.goal_x), int(f.goal_y), int(f.goal_z)),
                fire={c: getattr(f, c) for c in FIRE_COLUMNS})
        for f in fires.itertuples()
    ]
    city_id = config_hash({"city": dataclasses.asdict(cfg.city)})
    return Scenario(city.city_type, city.grid, missions, city.buildings, city_id, tuple(city.base_voxel),
                    tuple(city.band_m), tuple(city.band_z))


class _LastScenario:
    """The scenario of the last run of this process and its planning grids, kept for the next run.

    A sweep runs the planners of one (city, seed) one after another (conf/experiment/paper.yaml
    puts the planner innermost), and a worker process runs many jobs: a city and its inflated
    grid depend only on the city config, the fires on (city, fire config, days, seed)
    (the determinism rule), so rebuilding them for every planner only costs time (2-3 s a
    `large` run). One entry: on a miss the old one is dropped before the new one is built,
    so a run's peak memory is never more than without it. Grids are immutable
    (:class:`uavfire.grid.VoxelGrid`) and each run gets fresh reservations.
    """

    key: str | None = None
    scenario: Scenario | None = None
    plan_grids: dict = {}

    @classmethod
    def get(cls, key: str, build) -> Scenario:
        if key != cls.key:
            cls.key, cls.scenario, cls.plan_grids = None, None, {}
            cls.scenario, cls.key = build(), key
        return cls.scenario

    @classmethod
    def keep_only(cls, key: str) -> None:
        """Drop the kept scenario unless it is ``key``'s: called before a run's peak memory is
        reset, so a run is never charged for the grids of the city before it (a small-city run
        after a large one recorded 770-850 MB instead of its own 300-400)."""
        if key != cls.key:
            cls.clear()

    @classmethod
    def plan_grid(cls, sc: Scenario, key: tuple, build):
        if cls.scenario is not sc:  # a scenario built outside the cache: nothing to share
            return build()
        if key not in cls.plan_grids:
            cls.plan_grids[key] = build()
        return cls.plan_grids[key]

    @classmethod
    def clear(cls) -> None:
        cls.key, cls.scenario, cls.plan_grids = None, None, {}


def scenario_key(config: dict, seed: int) -> str:
    """What a run's scenario depends on: the city or the map (and its file's size and time),
    its scenario file and mission count, the fire model, the period and the seed."""
    key = {k: config.get(k) for k in ("city", "map", "scen", "missions", "fire", "days")} | {"seed": int(seed)}
    for k in ("map", "scen"):
        if config.get(k) and Path(config[k]).is_file():
            st = Path(config[k]).stat()
            key[f"{k}_file"] = [st.st_size, st.st_mtime_ns]
    return config_hash(key)


def airspace(cfg: Config, sc: Scenario) -> Airspace:
    """The shared airspace of one run: the planning grid (inflated by D_min unless
    ``fleet.inflate`` is off; the take-off shaft kept) and fresh reservations."""
    from uavfire.grid import inflate

    plan_grid = sc.grid
    if cfg.fleet.inflate and sc.band_m is not None:
        bx, by, _ = sc.base
        shaft = [(bx, by, z) for z in range(sc.grid.nz) if sc.grid.occ[z, by, bx] == 0 and z <= sc.band_z[0]]
        plan_grid = _LastScenario.plan_grid(sc, (float(cfg.fleet.d_min_m), tuple(shaft)),
                                            lambda: inflate(sc.grid, cfg.fleet.d_min_m, keep=shaft))
    # the move set: pitch-limited on a city (eq. 13), the 26 unit moves on a MovingAI map
    motion = cfg.motion.move_set(cfg.uav.max_pitch_deg, on_city=sc.band_m is not None)
    top = sc.band_z[0] if sc.band_z is not None else None
    return Airspace(sc.grid, plan_grid, sc.base, cfg.fleet, cfg.uav, sc.band_m, motion=motion, takeoff_top_z=top)


def planner_info(cfg: Config) -> dict:
    """Columns that name the planner's weights and the deconfliction method in every row."""
    p = cfg.planner
    return {"a": float(getattr(p, "a", float("nan"))), "b": float(getattr(p, "b", float("nan"))),
            "fleet_method": str(cfg.fleet.method)}


#: the trajectories columns a mission provides (the run adds run_id, config_hash and seed)
TRAJ_ROW = TRAJ_COLUMNS


def _concat_columns(parts: list[dict], names: list[str]) -> dict | None:
    """Dicts of equal-length column arrays joined into one (None when there are no rows)."""
    parts = [p for p in parts if len(p[names[0]])]
    if not parts:
        return None
    return {n: np.concatenate([p[n] for p in parts]) for n in names}


#: experiment hashes (config without seed) this process has flown a warm-up mission for
_WARMED: set[str] = set()
#: whether this process has yet to start a run: only its first run records the cold start
#: (``startup_s``, ``first_plan_s``); in a sweep worker the process age at a later job's start
#: would be the time of the jobs before it, not a start-up
_COLD_START_PENDING = True


def warmup_mission(missions: list) -> "Mission":
    """The mission flown, untimed and in a fresh airspace, before a run's timed ones: the
    one nearest its start (ties by fire id). Any mission compiles or loads the same kernels,
    and the nearest costs least (the first one used to cost a run 3-7 % of its time); no
    planner carries state from it (RRT* seeds each problem from its own start and goal)."""
    return min(missions, key=lambda m: (float(np.linalg.norm(np.subtract(m.goal, m.start))), m.fire_id))


def run_rows(cfg: Config, sc: Scenario, planner, seed: int, run_id: str, cfg_hash: str = "", timings=None):
    """Every mission of a scenario, in time order; returns the run tables (without partitions):
    missions, legs, trajectories and leg_traces (:data:`~uavfire.schema.RUN_TABLES`).

    ``cfg_hash`` is the experiment's :func:`~uavfire.results.experiment_hash` (the
    config without its seed), the same for every seed of one planner config.
    ``timings`` (a dict), if given, receives ``airspace_s``, ``warmup_s`` (the untimed
    warm-up mission, :func:`warmup_mission`: kernel compiles or cache loads), ``first_plan_s`` and
    ``first_plan_cpu_s`` (process start to the end of that first mission, wall and CPU)
    and ``missions_s`` (the timed missions, wall).
    """
    t0 = time.perf_counter()
    air = airspace(cfg, sc)
    info = planner_info(cfg)
    t1 = time.perf_counter()
    # compile / load kernels outside the timed missions; a process that has flown this
    # config (another seed of it) has nothing left to load: a sweep worker warms up once
    # per (city, planner config), not once per seed (``warmup_s`` 0 on the later seeds)
    warm = bool(sc.missions) and not (cfg_hash and cfg_hash in _WARMED)
    if warm:
        m = warmup_mission(sc.missions)
        run_mission(air.fresh(), planner, m.fire_id, m.time_s, m.goal, info, start=m.start)
        if cfg_hash:
            _WARMED.add(cfg_hash)
    t2 = time.perf_counter()
    if timings is not None:
        timings.update(airspace_s=t1 - t0, warmup_s=t2 - t1)
        age = process_age_s()
        if age is not None and warm:
            timings["first_plan_s"] = age
            timings["first_plan_cpu_s"] = time.process_time()  # the same span in CPU seconds
    missions, legs, trajs, traces = [], [], [], []
    log.debug("%s seed %d: %d missions on a %s grid, planner %s", sc.label, seed, len(sc.missions),
              "x".join(map(str, sc.grid.shape)), planner.name)
    # a bar on a terminal, a line every 30 s in a log file or CI
    bar = Progress(sorted(sc.missions, key=lambda m: (m.time_s, m.fire_id)), len(sc.missions),
                   f"{sc.label} seed {seed} {planner.name}", unit="fire", logger=log)
    for m in bar:
        if not sc.shared_airspace:  # independent queries: each flies alone
            air = air.fresh()
        else:  # missions come in fire-time order: flights that ended before this fire never conflict again
            air.reservations.forget_before(m.time_s)
        row, leg_rows, traj = run_mission(air, planner, m.fire_id, m.time_s, m.goal, info, m.optimal_m, m.start,
                                          traces=traces, columns=True)
        if row["status"] != "ok":
            bar.failed()
        missions.append({**row, **m.fire})
        legs.extend(leg_rows)
        trajs.append(traj)
    if timings is not None:
        timings["missions_s"] = time.perf_counter() - t2
    keys = {"run_id": run_id, "config_hash": cfg_hash, "seed": seed}
    # the missions' and legs' columns, concatenated: one frame a table, not one a mission
    t_df = _concat_columns(trajs, TRAJ_ROW)
    tr_df = _concat_columns(traces, TRACE_ROW)
    return (schema.assign_run("missions", schema.frame("missions", missions), **keys),
            schema.assign_run("legs", schema.frame("legs", legs), **keys),
            schema.assign_run("trajectories", schema.frame("trajectories", t_df, only=TRAJ_ROW), **keys),
            schema.assign_run("leg_traces", schema.frame("leg_traces", tr_df, only=TRACE_ROW), **keys))


def stage_timings(timings: dict, legs: pd.DataFrame) -> dict:
    """Where one run's time went, seconds (the manifest's ``timings_s``; docs/results.md).

    ``planning_s`` and ``deconfliction_s`` sum the legs' ``plan_runtime_s`` and
    ``deconflict_runtime_s`` (SIPP's search counts as deconfliction);
    ``smoothing_checks_s`` is the rest of the timed missions (smoothing, eq. 11-14
    checks, separation, returns, rows). :meth:`ResultStore.write_run` adds ``write_s``.
    """
    plan = float(np.nansum(legs["plan_runtime_s"])) if len(legs) else 0.0
    deconf = float(np.nansum(legs["deconflict_runtime_s"])) if len(legs) else 0.0
    missions = timings.get("missions_s", 0.0)
    out = {"city_s": timings["city_s"], "airspace_s": timings.get("airspace_s", 0.0),
           "warmup_s": timings.get("warmup_s", 0.0), "planning_s": plan, "deconfliction_s": deconf,
           "smoothing_checks_s": max(0.0, missions - plan - deconf)}
    if "startup_s" in timings:  # the cold start: only the first run of a process
        for k in ("startup_s", "first_plan_s", "first_plan_cpu_s"):
            if k in timings:
                out[k] = timings[k]
    return {k: round(float(v), 4) for k, v in out.items()}


def seed_config(config: dict, seed: int) -> dict:
    """The config of the single-seed run ``seed`` of an experiment."""
    return {**config, "seed": int(seed), "reps": 1}


def run_experiment(cfg: Config, config: dict, store: ResultStore, progress=None) -> list[dict]:
    """Run seeds ``cfg.seed .. cfg.seed + cfg.reps - 1``; returns one summary per seed.

    ``config`` is the resolved config as a plain dict (it is hashed and stored).
    """
    from uavfire.planners import make_planner

    if cfg.map is None:
        check(cfg.city is not None, "city", cfg.city, "give a city preset (city=small|dual|large) or map=PATH")
    elif not Path(cfg.map).is_file():
        raise ConfigError(f"map={cfg.map!r} is not a file; give a MovingAI .map or .3dmap file")
    check(cfg.fleet is not None, "fleet", cfg.fleet, "give a fleet config (fleet=default)")
    planner = make_planner(cfg.planner)
    # interpreter, imports, config: before the process's first run's work (None for later runs)
    global _COLD_START_PENDING
    startup_s = process_age_s() if _COLD_START_PENDING else None
    _COLD_START_PENDING = False
    out = []
    for seed in range(cfg.seed, cfg.seed + cfg.reps):
        sconf = seed_config(config, seed)
        run_id = config_hash(sconf)
        if store.has_run(run_id):
            out.append({"seed": seed, "run_id": run_id, "skipped": True, "missions": None})
            continue
        key = scenario_key(config, seed)
        # the previous seed's scenario and tables: this loop's names held them through the next
        # city's build (a 4-seed `large` run: each later run started 500 MB above the first)
        sc = missions = legs = traj = traces = None
        _LastScenario.keep_only(key)
        per_run = reset_peak_rss()  # this run's peak, not an earlier run's in the same worker
        start_mb = rss_mb()  # what the process holds before the run: its interpreter, libraries, kernels
        t0 = time.perf_counter()
        sc = _LastScenario.get(key,
                               lambda: map_scenario(cfg, seed) if cfg.map else city_scenario(cfg, seed))
        if sc.buildings is not None:
            store.write_city(sc.label, seed, sc.city_id, sc.buildings, sconf)
        timings = {"city_s": time.perf_counter() - t0}
        if startup_s is not None and seed == cfg.seed:
            timings["startup_s"] = startup_s
        missions, legs, traj, traces = run_rows(cfg, sc, planner, seed, run_id, experiment_hash(sconf), timings)
        store.write_run(run_id, sconf, sc.label, planner.name,
                        {"missions": missions, "legs": legs, "trajectories": traj, "leg_traces": traces},
                        resources={"peak_rss_mb": round(peak_rss_mb(), 1), "peak_rss_scope": "run" if per_run else "process",
                                   "start_rss_mb": None if start_mb is None else round(start_mb, 1),
                                   "timings_s": stage_timings(timings, legs)})
        ok = int((missions["status"] == "ok").sum())
        out.append({"seed": seed, "run_id": run_id, "skipped": False, "missions": len(missions), "ok": ok})
        if progress is not None:
            progress(out[-1])
    return out
