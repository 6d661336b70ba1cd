"""``python -m uavfire.check RESULTS_DIR``: independent separation check of saved trajectories.

Reads the ``trajectories`` table of every complete run (docs/results.md), groups
it by run and by ``smoothed``, joins missions whose time windows overlap (from the
first take-off to the last arrival plus the run's ``fleet.on_station_s``: they
share the airspace), and runs :func:`uavfire.fleet.check_separation` on each such
set, each UAV live until its time on station ends -- or, for runs with
``fleet.reserve_returns`` (the trajectories then end with the return flight),
until it has landed: pairwise distance >= D_min
at time steps <= 0.1 s, and -- when the run's grid can be rebuilt from its
manifest config (a city preset and seed, or a MovingAI map) -- no contact with a
non-free voxel. D_min is the run's ``fleet.d_min_m`` (5 m when absent) unless
``--d-min-m`` overrides it.

Prints one line per violation and per damaged run (its file and why) and a
summary. Exit status: 0 no violation, 1 at least one violation or damaged run
(which could not be checked), 2 bad input (not a directory, no intact run,
missing columns).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from uavfire import log as ulog


COLUMNS = ("run_id", "seed", "fire_id", "uav", "smoothed", "t_s", "x_m", "y_m", "z_m")
DEFAULT_D_MIN_M = 5.0


def _grid_for(config: dict, seed: int):
    """The run's grid, rebuilt from its config; (grid, None) or (None, reason)."""
    try:
        if config.get("map"):
            from uavfire.io.movingai import read_3dmap, read_map

            path = Path(config["map"])
            return (read_3dmap(path) if path.suffix == ".3dmap" else read_map(path)), None
        if config.get("city"):
            from uavfire.city import build_city
            from uavfire.city.config import city_config

            return build_city(city_config(config["city"]), int(seed)).grid, None
    except Exception as exc:  # the grid is a bonus; separation is checked regardless
        return None, f"{type(exc).__name__}: {exc}"
    return None, "no city or map in the run's config"


def check_results(root, d_min_m: float | None = None, dt_s: float = 0.1, obstacles: bool = True, out=None):
    """Check every mission of a results directory; returns violations + damaged runs.

    A damaged run (docs/results.md: empty or truncated manifest, missing or corrupt
    file) is named with its file and counted, since it could not be checked.

    Raises
    ------
    ValueError
        Bad input (the CLI exits with status 2).
    """
    from uavfire.fleet import check_separation
    from uavfire.results import ResultStore, ResultsError

    out = sys.stdout if out is None else out
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"RESULTS_DIR={str(root)!r} is not a directory")
    store = ResultStore(root)
    try:
        df = store.load("trajectories")
    except ResultsError as exc:
        raise ValueError(str(exc)) from None
    missing = [c for c in COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{root}: the trajectories table lacks columns {missing} (docs/results.md)")
    manifests = {m["run_id"]: m for m in store.runs()}
    damaged = store.damaged()
    for d in damaged:
        print(f"damaged: {d} (not checked; the next bench with this run's config reruns it)", file=out)

    def scenario_key(item):
        (run_id, seed, smoothed), _ = item
        config = manifests.get(run_id, {}).get("config", {}) or {}
        return json.dumps([config.get("city"), config.get("map")], sort_keys=True, default=str), int(seed), run_id, smoothed

    # runs of one scenario (city config and seed) side by side, so its grid is rebuilt once
    # and only one grid is held at a time (a large city is 100 M voxels)
    groups = sorted(df.groupby(["run_id", "seed", "smoothed"], sort=True), key=scenario_key)
    cached: tuple = (None, (None, "not built"))
    n_viol = 0
    n_groups = 0
    for item in groups:
        (run_id, seed, smoothed), run = item
        config = manifests.get(run_id, {}).get("config", {}) or {}
        fleet = config.get("fleet") or {}
        d_min = d_min_m if d_min_m is not None else float(fleet.get("d_min_m", DEFAULT_D_MIN_M))
        hold_s = float(fleet.get("on_station_s", float("inf")))
        if fleet.get("reserve_returns", False) and hold_s != float("inf"):
            hold_s = 0.0  # each trajectory ends with its return flight: out of the airspace once landed
        grid = None
        if obstacles:
            key = scenario_key(item)[:2]
            if cached[0] != key:
                cached = (None, (None, ""))  # free the previous grid first
                cached = (key, _grid_for(config, int(seed)))
                if cached[1][0] is None:
                    print(f"note: run {run_id} seed {seed}: obstacle contact not checked ({cached[1][1]})", file=out)
            grid = cached[1][0]
        for _fires, g in _airspace_sets(run, hold_s):
            keys = sorted(set(zip(g["fire_id"], g["uav"])))
            trajs = []
            for f, u in keys:
                tu = g[(g["fire_id"] == f) & (g["uav"] == u)].sort_values("t_s", kind="stable")
                trajs.append((tu["t_s"].to_numpy(), tu[["x_m", "y_m", "z_m"]].to_numpy()))
            n_groups += 1
            for v in check_separation(trajs, d_min, grid, dt_s, hold_s=hold_s):
                n_viol += 1
                fa, ua = keys[v.uav_a]
                other = f" fire {keys[v.uav_b][0]} uav {keys[v.uav_b][1]}" if v.uav_b >= 0 else ""
                what = f"distance {v.value_m:.3f} m < {v.limit_m:.3f} m" if v.kind == "separation" else \
                    f"inside a voxel of occupancy {int(v.value_m)}"
                print(f"run {run_id} seed {seed} smoothed={bool(smoothed)}: {v.kind}: fire {fa} uav {ua}{other} "
                      f"at t={v.t_s:.2f} s ({v.x_m:.1f}, {v.y_m:.1f}, {v.z_m:.1f}) m: {what}"
                      f" [{v.n_samples} samples]", file=out)
    print(f"checked {n_groups} trajectory sets: {n_viol} violation(s)"
          + (f"; {len(damaged)} damaged run(s) not checked" if damaged else ""), file=out)
    return n_viol + len(damaged)


def _airspace_sets(run, hold_s: float):
    """Missions of one run grouped by overlapping time windows: ``[(fire_ids, rows)]``."""
    hold = hold_s if hold_s != float("inf") else 0.0
    w = run.groupby("fire_id")["t_s"].agg(["min", "max"]).sort_values("min")
    sets, cur, end = [], [], -float("inf")
    for fire, (lo, hi) in w.iterrows():
        if cur and lo > end:
            sets.append(cur)
            cur = []
        cur.append(fire)
        end = max(end, hi + hold) if len(cur) > 1 else hi + hold
    if cur:
        sets.append(cur)
    return [(s, run[run["fire_id"].isin(s)]) for s in sets]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m uavfire.check", description=__doc__.splitlines()[0])
    ap.add_argument("results_dir", help="a results directory (out= of uavfire.bench)")
    ap.add_argument("--d-min-m", type=float, default=None, help="UAV-UAV separation (default: the run's fleet.d_min_m)")
    ap.add_argument("--dt-s", type=float, default=0.1, help="time step, <= 0.1 s")
    ap.add_argument("--no-obstacles", action="store_true", help="skip the obstacle-contact check")
    ulog.add_arguments(ap)
    args = ap.parse_args(argv)
    ulog.configure(args)
    try:
        if args.d_min_m is not None and not args.d_min_m > 0:
            raise ValueError(f"--d-min-m={args.d_min_m} is not allowed; must be > 0")
        if not 0 < args.dt_s <= 0.1:
            raise ValueError(f"--dt-s={args.dt_s} is not allowed; must be in (0, 0.1]")
        n = check_results(args.results_dir, args.d_min_m, args.dt_s, not args.no_obstacles)
    except ValueError as exc:
        logging.getLogger(__name__).error("%s", exc)
        return 2
    return 1 if n else 0


if __name__ == "__main__":
    sys.exit(main())
