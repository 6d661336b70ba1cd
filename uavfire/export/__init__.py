"""Ground-station export of flown missions: QGroundControl ``.plan`` and MAVLink WPL 110 (docs/export.md).

Public API::

    load_fire(results, city, planner, seed, fire) -> FireFlights   # from a results directory
    leg_mission(t_s, points_m, frame, ...) -> LegMission             # one leg's mission items
    plan_text(leg, cruise_mps=..., hover_mps=...) / wpl_text(leg)   # the two file formats
    douglas_peucker(points_m, tolerance_m)                           # the thinning

The command line is ``python -m uavfire.export`` (:mod:`uavfire.export.__main__`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from uavfire.city.config import city_config as city_config_of
from uavfire.city.osm import read_osm_city
from uavfire.errors import ConfigError, check
from uavfire.export.formats import plan_text, wpl_text
from uavfire.export.mission import LegMission, leg_mission
from uavfire.export.thin import TOLERANCE_M, douglas_peucker
from uavfire.fleet.returns import outbound_part
from uavfire.geo import DEFAULT_ORIGIN, GeoFrame
from uavfire.results import ResultStore

__all__ = ["FireFlights", "LegMission", "TOLERANCE_M", "city_frame", "douglas_peucker", "leg_mission", "load_fire",
           "plan_text", "wpl_text"]


@dataclass
class FireFlights:
    """What the export needs of one fire of one run."""

    city: str
    planner: str
    seed: int
    fire_id: int
    run_id: str
    config: dict
    #: the flown trajectories (``smoothed`` rows) of the fire's ok legs
    trajectories: pd.DataFrame
    legs: pd.DataFrame


def _names(values) -> str:
    vals = sorted(set(values), key=lambda v: (str(type(v)), v))
    return ", ".join(str(v) for v in vals) if vals else "none"


def load_fire(results, city: str, planner: str, seed: int, fire: int, run_id: str | None = None) -> FireFlights:
    """One fire's flights from a results directory (read through its run manifests).

    Raises
    ------
    ConfigError
        Naming what the results hold when the city, planner, seed, run or fire
        is not there, or when the fire has no flown trajectory.
    """
    root = Path(results)
    check(root.is_dir(), "RESULTS", str(results), "must be a results directory (out= of uavfire.bench)")
    runs = ResultStore(root).runs()
    check(bool(runs), "RESULTS", str(results), "holds no complete runs (no _runs/*.json manifests)")
    check(city in {r["city"] for r in runs}, "--city", city, f"the results hold cities: {_names(r['city'] for r in runs)}")
    runs = [r for r in runs if r["city"] == city]
    check(planner in {r["planner"] for r in runs}, "--planner", planner,
          f"the results hold planners for city {city}: {_names(r['planner'] for r in runs)}")
    runs = [r for r in runs if r["planner"] == planner]
    seeds = [int(r["config"]["seed"]) for r in runs]
    check(int(seed) in seeds, "--seed", seed, f"the results hold seeds for {city} / {planner}: {_names(seeds)}")
    runs = [r for r in runs if int(r["config"]["seed"]) == int(seed)]
    if run_id is not None:
        check(run_id in {r["run_id"] for r in runs}, "--run", run_id, f"runs of this seed: {_names(r['run_id'] for r in runs)}")
        runs = [r for r in runs if r["run_id"] == run_id]
    check(len(runs) == 1, "--run", run_id, f"{len(runs)} runs match (different configs): give one of "
          f"{_names(r['run_id'] for r in runs)}")
    run = runs[0]
    missions = pd.read_parquet(root / run["files"]["missions"])
    fires = missions["fire_id"].astype(int).tolist()
    check(int(fire) in fires, "--fire", fire, f"run {run['run_id']} holds fires: {_names(fires)}")
    m = missions[missions["fire_id"] == int(fire)].iloc[0]
    traj = pd.read_parquet(root / run["files"]["trajectories"])
    traj = traj[(traj["fire_id"] == int(fire)) & traj["smoothed"].astype(bool)]
    # a sortie saved with its reserved return flight: keep the way out (the way home is rebuilt)
    traj = pd.concat([g.iloc[: outbound_part(g["t_s"], g[["x_m", "y_m", "z_m"]].to_numpy())]
                      for _, g in traj.sort_values(["uav", "t_s"], kind="stable").groupby("uav")]
                     or [traj])
    check(len(traj) > 0, "--fire", fire, f"the fire ended {m['status']!r} with no flown trajectory "
          f"({m['message'] or 'no message'}); nothing to fly")
    legs = pd.read_parquet(root / run["files"]["legs"])
    legs = legs[legs["fire_id"] == int(fire)]
    return FireFlights(city, planner, int(seed), int(fire), run["run_id"], run["config"], traj, legs)


def city_frame(city_config: dict) -> GeoFrame:
    """The geo-reference of a run's city (its ``config["city"]``).

    A Monte Carlo city's origin is in its config (results written before the
    origin existed get :data:`uavfire.geo.DEFAULT_ORIGIN`); an OSM city's origin is
    derived from its source, which is read again.
    """
    if "source" in city_config:
        _, derived, _ = read_osm_city(city_config_of(city_config))
        return GeoFrame.of(derived)
    lat, lon, alt = (city_config.get(k, d) for k, d in zip(("origin_lat_deg", "origin_lon_deg", "origin_alt_m"),
                                                           DEFAULT_ORIGIN))
    return GeoFrame(lat, lon, alt)


