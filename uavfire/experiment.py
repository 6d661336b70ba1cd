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

Not yet here (issues 5 and 6): fleets of several UAVs, time-window
deconfliction, smoothing, range/endurance feasibility and shared airspace between
overlapping missions. A mission is one UAV's flight, and its row says so
(``n_uav = 1``).
"""

from __future__ import annotations

import dataclasses
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from uavfire.config import Config, ConfigError, check
from uavfire.problem import PlanResult, Problem, Status
from uavfire.results import ResultStore, config_hash


@dataclass(frozen=True)
class Mission:
    """One flight to plan: from ``start`` to ``goal`` (voxels), dispatched at ``time_s``."""

    fire_id: int
    time_s: float
    start: tuple
    goal: tuple
    optimal_m: float = float("nan")


@dataclass
class Scenario:
    """What one seed of a scenario source provides."""

    label: str
    grid: object
    missions: list
    buildings: pd.DataFrame | None = None
    city_id: str = ""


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
    return Scenario(map_label(map_path), grid, missions)


def city_scenario(cfg: Config, seed: int) -> Scenario:
    """The Monte Carlo city of (city type, seed) and its fires over ``cfg.days``."""
    from uavfire.city import build_city
    from uavfire.fire import sample_fires

    city = build_city(cfg.city, seed)
    fires = sample_fires(city, cfg.fire, seed, cfg.days)
    missions = [
        Mission(int(f.fire_id), float(f.time_s), tuple(city.base_voxel), (int(f.goal_x), int(f.goal_y), int(f.goal_z)))
        for f in fires.itertuples()
    ]
    city_id = config_hash({"city": dataclasses.asdict(cfg.city)})
    return Scenario(city.city_type, city.grid, missions, city.buildings, city_id)


def plan_safely(planner, problem: Problem) -> PlanResult:
    """A planner's result, or an ``error`` result if it raised: a failure is a row, never a crash."""
    t0 = time.perf_counter()
    try:
        return planner.plan(problem)
    except Exception as exc:  # noqa: BLE001 - recorded in the row, with its traceback
        msg = f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=3)}"
        return PlanResult(Status.ERROR, message=msg, runtime_s=time.perf_counter() - t0)


def mission_rows(sc: Scenario, planner, uav, seed: int, run_id: str):
    """Plan every mission of a scenario; returns the three run tables (without partitions)."""
    missions, legs, traj = [], [], []
    bar = tqdm(sc.missions, desc=f"{sc.label} seed {seed} {planner.name}", unit="fire", leave=False,
               disable=not sys.stderr.isatty())  # a bar in a terminal, quiet in logs and CI
    for m in bar:
        r = plan_safely(planner, Problem(sc.grid, m.start, m.goal, uav, t0_s=m.time_s))
        base = {"run_id": run_id, "seed": seed, "fire_id": m.fire_id}
        missions.append({
            **base, "time_s": m.time_s, "status": str(r.status), "message": r.message,
            "start_x": m.start[0], "start_y": m.start[1], "start_z": m.start[2],
            "goal_x": m.goal[0], "goal_y": m.goal[1], "goal_z": m.goal[2],
            "n_uav": 1, "length_m": r.length_m, "duration_s": r.duration_s,
            "arrival_s": float(r.times_s[-1]) if r.ok else float("nan"),
            "iterations": int(r.iterations), "converge_iter": int(r.converge_iter),
            "runtime_s": r.runtime_s, "optimal_m": m.optimal_m,
        })
        legs.append({
            **base, "uav": 0, "role": "suppression", "status": str(r.status), "launch_s": m.time_s,
            "arrival_s": float(r.times_s[-1]) if r.ok else float("nan"), "length_m": r.length_m,
            "duration_s": r.duration_s, "n_waypoints": int(len(r.path)),
        })
        if r.ok:
            pts = sc.grid.voxel_to_world(r.path)
            traj.append(pd.DataFrame({
                "run_id": run_id, "seed": seed, "fire_id": m.fire_id, "uav": 0, "smoothed": False,
                "t_s": r.times_s, "x_m": pts[:, 0], "y_m": pts[:, 1], "z_m": pts[:, 2],
            }))
    traj_df = pd.concat(traj, ignore_index=True) if traj else pd.DataFrame(
        {c: pd.Series(dtype=t) for c, t in TRAJECTORY_DTYPES.items()})
    return (pd.DataFrame(missions).astype(MISSION_DTYPES, errors="ignore") if missions else empty(MISSION_DTYPES),
            pd.DataFrame(legs).astype(LEG_DTYPES) if legs else empty(LEG_DTYPES),
            traj_df.astype(TRAJECTORY_DTYPES))


MISSION_DTYPES = {
    "run_id": "string", "seed": "int64", "fire_id": "int64", "time_s": "float64", "status": "string",
    "message": "string", "start_x": "int64", "start_y": "int64", "start_z": "int64", "goal_x": "int64",
    "goal_y": "int64", "goal_z": "int64", "n_uav": "int64", "length_m": "float64", "duration_s": "float64",
    "arrival_s": "float64", "iterations": "int64", "converge_iter": "int64", "runtime_s": "float64",
    "optimal_m": "float64",
}
LEG_DTYPES = {
    "run_id": "string", "seed": "int64", "fire_id": "int64", "uav": "int64", "role": "string",
    "status": "string", "launch_s": "float64", "arrival_s": "float64", "length_m": "float64",
    "duration_s": "float64", "n_waypoints": "int64",
}
TRAJECTORY_DTYPES = {
    "run_id": "string", "seed": "int64", "fire_id": "int64", "uav": "int64", "smoothed": "bool",
    "t_s": "float64", "x_m": "float64", "y_m": "float64", "z_m": "float64",
}


def empty(dtypes: dict) -> pd.DataFrame:
    return pd.DataFrame({c: pd.Series(dtype=t) for c, t in dtypes.items()})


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
    planner = make_planner(cfg.planner)
    uav = cfg.uav.spec()
    out = []
    for seed in range(cfg.seed, cfg.seed + cfg.reps):
        sconf = seed_config(config, seed)
        run_id = config_hash(sconf)
        if store.has_run(run_id):
            out.append({"seed": seed, "run_id": run_id, "skipped": True, "missions": None})
            continue
        sc = map_scenario(cfg, seed) if cfg.map else city_scenario(cfg, seed)
        if sc.buildings is not None:
            store.write_city(sc.label, seed, sc.city_id, sc.buildings, sconf)
        if sc.missions:  # compile / load kernels and fault in buffers outside the timed missions
            m = sc.missions[0]
            plan_safely(planner, Problem(sc.grid, m.start, m.goal, uav, t0_s=m.time_s))
        missions, legs, traj = mission_rows(sc, planner, uav, seed, run_id)
        store.write_run(run_id, sconf, sc.label, planner.name,
                        {"missions": missions, "legs": legs, "trajectories": traj})
        ok = int((missions["status"] == "ok").sum())
        out.append({"seed": seed, "run_id": run_id, "skipped": False, "missions": len(missions), "ok": ok})
        if progress is not None:
            progress(out[-1])
    return out
