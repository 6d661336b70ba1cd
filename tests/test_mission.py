"""One fire end to end: feasibility, shared fleet availability, shared airspace, failures as rows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavfire.fleet import FleetConfig, check_separation
from uavfire.grid import VoxelGrid
from uavfire import schema
from uavfire.motion import move_set
from uavfire.mission import Airspace, feasibility, return_leg, run_mission
from uavfire.planners.astar import AStar
from uavfire.problem import Status
from uavfire.uav import UAVSpec

INFO = {"a": math.nan, "b": math.nan, "fleet_method": "resolve"}


def open_air(uav=UAVSpec(), **fleet):
    """An open airspace flown with the pitch-limited move set, as city missions are."""
    occ = np.zeros((8, 30, 30), np.uint8)
    grid = VoxelGrid(occ, cell_m=5.0)
    return Airspace(grid, grid, (2, 2, 0), FleetConfig(**{"smooth": False, **fleet}), uav, band_m=None,
                    motion=move_set("pitch_limited", uav.max_pitch_deg, 2))


def test_a_mission_row_sums_its_legs():
    air = open_air()
    row, legs, traj = run_mission(air, AStar(), 0, 100.0, (25, 25, 4), INFO)
    assert row["status"] == "ok" and row["n_uav"] == 2 == row["n_ok"] == len(legs)
    assert row["length_m"] == pytest.approx(sum(lg["length_m"] for lg in legs))  # C1, eq. 7
    assert row["arrival_s"] == pytest.approx(max(lg["arrival_s"] for lg in legs))  # C2, eq. 10
    assert row["launch_s"] == 100.0 and row["dispatch_wait_s"] == 0.0
    assert set(traj["uav"]) == {0, 1} and (traj["fire_id"] == 0).all()
    for lg in legs:
        assert lg["return_length_m"] == pytest.approx(lg["length_m"])
        # climbs become descents on the way back: eq. 9 speeds swap
        assert lg["back_s"] == pytest.approx(lg["arrival_s"] + air.fleet.on_station_s + lg["return_s"])


def test_return_leg_swaps_climb_and_descent_speeds():
    uav = UAVSpec()
    out = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 30.0], [230.0, 0.0, 30.0]])
    length, t = return_leg(out, uav)
    assert length == pytest.approx(260.0)
    assert t == pytest.approx(10.0 + 30.0 / 5.0)  # level 230 m at 23 m/s, then down 30 m at 5 m/s


def test_range_and_endurance_make_a_leg_infeasible():
    assert feasibility(7000, 300, 7000, 300, 600, UAVSpec()) == ""
    assert "exceeds range uav.range_m=15000" in feasibility(8000, 300, 8000, 300, 600, UAVSpec())
    assert "exceeds endurance" in feasibility(1000, 1500, 1000, 1500, 600, UAVSpec())
    air = open_air(uav=UAVSpec(range_m=200.0))
    row, legs, _ = run_mission(air, AStar(), 3, 0.0, (25, 25, 4), INFO)
    assert row["status"] == "infeasible" and "uav 0: round trip" in row["message"]
    assert all(lg["status"] == "infeasible" for lg in legs)
    assert math.isnan(row["length_m"]) and math.isnan(row["arrival_s"])


def test_shared_fleet_makes_a_later_fire_wait_for_free_uavs():
    air = open_air(availability="shared", turnaround_s=120.0, on_station_s=60.0)
    r1, legs1, _ = run_mission(air, AStar(), 0, 0.0, (25, 25, 4), INFO)
    r2, _, _ = run_mission(air, AStar(), 1, 10.0, (25, 5, 4), INFO)
    assert r1["status"] == r2["status"] == "ok"
    ready = max(lg["back_s"] for lg in legs1) + 120.0
    assert r2["launch_s"] == pytest.approx(ready)
    assert r2["dispatch_wait_s"] == pytest.approx(ready - 10.0)
    assert r2["arrival_s"] > ready  # the wait is part of the arrival time
    # a bigger pool serves the second fire at once
    air = open_air(availability="shared", shared_fleet_size=4)
    run_mission(air, AStar(), 0, 0.0, (25, 25, 4), INFO)
    r2, _, _ = run_mission(air, AStar(), 1, 10.0, (25, 5, 4), INFO)
    assert r2["dispatch_wait_s"] == 0.0


def test_overlapping_missions_share_the_airspace():
    air = open_air(launch_interval_s=0.0)
    _, _, t1 = run_mission(air, AStar(), 0, 0.0, (25, 25, 4), INFO)
    r2, _, t2 = run_mission(air, AStar(), 1, 0.0, (24, 20, 4), INFO)  # same take-off, same time
    assert r2["status"] == "ok"
    assert r2["conflicts"] >= 1 and (r2["wait_s"] > 0 or r2["altitude_shifts"] > 0)
    trajs = [(g.t_s.to_numpy(), g[["x_m", "y_m", "z_m"]].to_numpy())
             for _, g in pd_concat(t1, t2).groupby(["fire_id", "uav"])]
    # each trajectory ends with its reserved return flight: the UAV leaves the airspace on landing
    assert check_separation(trajs, air.fleet.d_min_m, air.grid, hold_s=0.0) == []
    assert all(np.allclose(p[-1], air.grid.voxel_to_world(air.base)) for _, p in trajs)


def pd_concat(*frames):
    import pandas as pd

    return pd.concat(frames, ignore_index=True)


def test_failures_are_rows():
    air = open_air()
    air.plan_grid.occ[:, 10, :] = 1  # a wall: the goal side is cut off
    row, legs, traj = run_mission(air, AStar(), 7, 0.0, (25, 25, 4), INFO)
    assert row["status"] == "unreachable" and "not reachable" in row["message"] and len(traj) == 0
    assert [lg["status"] for lg in legs] == ["unreachable", "unreachable"]

    class Broken:
        name = "broken"

        def plan(self, problem):
            raise RuntimeError("kernel fell over")

    row, legs, _ = run_mission(open_air(), Broken(), 8, 0.0, (25, 25, 4), INFO)
    assert row["status"] == str(Status.ERROR) and "kernel fell over" in row["message"]


def test_rows_follow_the_schema():
    m = schema.frame("missions", [])
    assert len(m) == 0 and m.dtypes["length_m"] == "float64" and m.dtypes["status"] == "string"
    assert schema.frame("legs", []).dtypes["smoothed"] == "bool"
    row, legs, traj = run_mission(open_air(), AStar(), 5, 0.0, (25, 25, 4), INFO)
    # a mission gives every column of its tables but the run's keys, with the schema's dtypes
    run_keys = {"run_id", "config_hash", "seed"}
    assert set(schema.columns("missions")) - set(row) == set() and set(row) == set(schema.columns("missions"))
    assert all(set(lg) == set(schema.columns("legs")) for lg in legs)
    assert set(traj.columns) == set(schema.columns("trajectories")) - run_keys
    with pytest.raises(ValueError, match="unknown column"):
        schema.frame("legs", [{**legs[0], "bogus": 1}])


def test_city_base_keeps_its_clearance_and_every_fire_gets_rows():
    from uavfire.config import compose, resolve
    from uavfire.experiment import city_scenario, run_rows

    cfg = resolve(compose(["city=small", "days=2", "seed=1"]))
    sc = city_scenario(cfg, 1)
    b = sc.buildings
    bx, by = (np.array(sc.base[:2]) + 0.5) * sc.grid.cell_m
    gap_x = np.maximum(np.abs(b.x_m - bx) - b.width_m / 2, 0)
    gap_y = np.maximum(np.abs(b.y_m - by) - b.depth_m / 2, 0)
    assert np.hypot(gap_x, gap_y).min() >= cfg.city.base_clearance_m
    from uavfire.planners import make_planner

    m, legs, traj, _traces = run_rows(cfg, sc, make_planner(cfg.planner), 1, "r", "h")
    assert len(m) == len(sc.missions) > 0 and len(legs) == 2 * len(m)
    # legs join their missions on (run, fire): each fire's legs carry its id, not a default
    j = legs.merge(m, on=["run_id", "seed", "fire_id"], suffixes=("_leg", ""), validate="many_to_one")
    assert len(j) == len(legs) and set(legs["fire_id"]) == set(m["fire_id"]) and m["fire_id"].nunique() > 1
    for fire, g in j.groupby("fire_id"):
        assert len(g) == int(g["n_uav"].iloc[0])
        assert (g[["goal_x_leg", "goal_y_leg", "goal_z_leg"]].iloc[0].to_numpy()
                == g[["goal_x", "goal_y", "goal_z"]].iloc[0].to_numpy()).all()  # UAV 0 flies to the fire's goal
    assert (m["config_hash"] == "h").all() and (legs["config_hash"] == "h").all() and (traj["config_hash"] == "h").all()
    assert (m["status"] == "ok").all(), m["message"].tolist()
    assert (m["separation_violations"] == 0).all() and (m["clearance_violations"] == 0).all()


def test_a_curve_given_up_after_the_fleet_check_is_checked_again(monkeypatch):
    """A smoothed curve that breaks a limit flies its grid path instead; that choice comes
    after the fleet's own separation check, so the fleet is checked again on what it flies
    and the row reports that check (a contested run once had UAVs 2 and 3 too close after
    such a switch, with the row still ok)."""
    import uavfire.mission as mission

    real_checks, real_flown = mission.leg_checks, mission.flown_violations
    calls = {"curve": 0, "flown": []}

    def checks(air, points_m):
        out = real_checks(air, points_m)
        off_centre = not np.allclose(np.mod(np.asarray(points_m)[:, :2] / air.grid.cell_m, 1.0), 0.5)
        if off_centre and calls["curve"] == 0:  # the first curve checked (uav 0's) "breaks" a limit
            calls["curve"] += 1
            out = {**out, "first": (0, out.get("first") or object())}
        return out

    def flown(*a, **k):
        v = real_flown(*a, **k)
        calls["flown"].append(v)
        return v

    monkeypatch.setattr(mission, "leg_checks", checks)
    monkeypatch.setattr(mission, "flown_violations", flown)
    air = open_air(smooth=True, launch_interval_s=0.0, size=3)
    row, legs, traj = run_mission(air, AStar(), 0, 0.0, (25, 25, 4), INFO)
    assert calls["curve"] == 1 and calls["flown"], "the switch must be followed by a new check"
    assert row["separation_violations"] == len(calls["flown"][-1])
    smoothed = {lg["uav"]: lg["smoothed"] for lg in legs}
    assert smoothed[0] is False
    u0 = traj[traj["uav"] == 0]
    cols = ["t_s", "x_m", "y_m", "z_m"]
    # the flown rows (smoothed=True, docs/results.md) of uav 0 are its grid path
    assert np.allclose(u0[u0["smoothed"]][cols].to_numpy(), u0[~u0["smoothed"]][cols].to_numpy())
    flown_rows = traj[traj["smoothed"]]
    trajs = [(g.t_s.to_numpy(), g[["x_m", "y_m", "z_m"]].to_numpy()) for _, g in flown_rows.groupby("uav")]
    independent = check_separation(trajs, air.fleet.d_min_m, air.grid, hold_s=0.0)
    assert (row["separation_violations"] == 0) == (independent == [])


def test_a_reused_city_gives_the_rows_of_a_freshly_built_one(tmp_path):
    """Runs of one (city, seed) in a process share its scenario and inflated grid
    (uavfire.experiment._LastScenario): a run after another planner's gives the rows it
    gives after a fresh build; another seed or fire model is another scenario."""
    import pandas as pd
    from omegaconf import OmegaConf

    from uavfire.config import compose, resolve
    from uavfire.experiment import _LastScenario, run_experiment, scenario_key
    from uavfire.results import ResultStore

    def run(out, planner, seed=0):
        cfg = compose(["city=small", "days=1.0", f"planner={planner}", f"seed={seed}", "reps=1", f"out={out}"])
        config = OmegaConf.to_container(cfg, resolve=True)
        run_experiment(resolve(cfg), config, ResultStore(out))
        return config

    _LastScenario.clear()
    config = run(tmp_path / "a", "astar")
    first = _LastScenario.scenario
    run(tmp_path / "a", "weighted_astar")
    assert _LastScenario.scenario is first  # reused, not rebuilt
    _LastScenario.clear()
    run(tmp_path / "b", "weighted_astar")  # the same run after a fresh build
    cols = ["fire_id", "status", "length_m", "arrival_s", "smoothed_length_m", "n_ok", "conflicts", "waits"]
    reused = pd.read_parquet(tmp_path / "a" / "missions" / "city=small" / "planner=weighted_astar")
    fresh = pd.read_parquet(tmp_path / "b" / "missions" / "city=small" / "planner=weighted_astar")
    assert len(fresh) > 0
    pd.testing.assert_frame_equal(reused.sort_values("fire_id")[cols].reset_index(drop=True),
                                  fresh.sort_values("fire_id")[cols].reset_index(drop=True))
    assert scenario_key(config, 1) != scenario_key(config, 0)
    assert scenario_key({**config, "fire": {**config["fire"], "alpha": 2.0}}, 0) != scenario_key(config, 0)
    _LastScenario.clear()


def test_a_runs_peak_memory_is_reset_after_the_previous_citys_grids_are_dropped(tmp_path, monkeypatch):
    """A worker keeps the last scenario for the next planner of the same (city, seed); when the
    next run needs another one, the kept one is dropped before the run's peak memory is reset,
    so its recorded peak holds none of the previous city's grids."""
    from omegaconf import OmegaConf

    import uavfire.experiment as E
    from uavfire.config import compose, resolve
    from uavfire.results import ResultStore

    held = []
    real = E.reset_peak_rss
    monkeypatch.setattr(E, "reset_peak_rss", lambda: (held.append(E._LastScenario.scenario), real())[1])

    def run(out, planner, seed):
        cfg = compose(["city=small", "days=0.5", f"planner={planner}", f"seed={seed}", "reps=1", f"out={out}"])
        E.run_experiment(resolve(cfg), OmegaConf.to_container(cfg, resolve=True), ResultStore(out))

    E._LastScenario.clear()
    run(tmp_path, "weighted_astar", 0)
    first = E._LastScenario.scenario
    run(tmp_path, "astar", 0)  # same scenario: kept through the reset, reused
    run(tmp_path, "astar", 1)  # another seed: dropped before the reset
    assert held == [None, first, None]
    import json
    for man in (tmp_path / "_runs").glob("*.json"):
        res = json.loads(man.read_text())
        # the kernel syncs its per-thread RSS counters lazily: VmRSS and VmHWM can differ by a few 100 kB
        assert 0 < res["start_rss_mb"] <= res["peak_rss_mb"] + 2.0 and res["peak_rss_scope"] == "run"
    E._LastScenario.clear()


def test_a_process_warms_up_once_per_config_and_the_rows_do_not_change():
    """The untimed warm-up mission loads kernels; a process that already flew one for this
    config (a sweep worker's next seed) skips it, and no row depends on whether it ran."""
    from uavfire import experiment
    from uavfire.config import compose, resolve
    from uavfire.experiment import city_scenario, run_rows
    from uavfire.planners import make_planner

    cfg = resolve(compose(["city=small", "days=1", "seed=0", "planner=weighted_astar"]))
    sc = city_scenario(cfg, 0)
    assert sc.missions
    experiment._WARMED.discard("warm-test")

    def rows(cfg_hash):
        timings = {}
        out = run_rows(cfg, sc, make_planner(cfg.planner), 0, "r", cfg_hash, timings)
        untimed = [df.drop(columns=[c for c in df.columns if c.endswith("runtime_s")]) for df in out]
        return untimed, timings

    first, t1 = rows("warm-test")
    again, t2 = rows("warm-test")
    unkeyed, t3 = rows("")  # without a config hash (benchmarks, library calls) it always warms up
    assert t1["warmup_s"] > 0 and "first_plan_s" in t1
    assert t2["warmup_s"] < t1["warmup_s"] / 10 and "first_plan_s" not in t2
    assert t3["warmup_s"] > t2["warmup_s"] and "first_plan_s" in t3
    for a, b in zip(first, again):
        assert a.drop(columns=["config_hash"]).equals(b.drop(columns=["config_hash"]))
    experiment._WARMED.discard("warm-test")
