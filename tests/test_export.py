"""Ground-station export (uavfire.export): QGC .plan, WPL 110, thinning, round trips, bad input.

The WPL files are read back with pymavlink's ``mavwp.MAVWPLoader`` (an independent
reader); the .plan files are checked field by field against QGroundControl's format.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf
from pymavlink import mavwp

from uavfire.city import build_city
from uavfire.config import ConfigError, compose, resolve
from uavfire.experiment import run_experiment
from uavfire.export import city_frame, douglas_peucker, leg_mission, load_fire, plan_text, wpl_text
from uavfire.export.__main__ import main as export_main
from uavfire.export.mission import (
    FRAME_GLOBAL_RELATIVE_ALT,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
)
from uavfire.geo import GeoFrame
from uavfire.grid import BUILDING
from uavfire.results import ResultStore

OVERRIDES = ["city=small", "planner=astar", "reps=1", "days=1", "seed=0"]


def polyline_distance_m(points_m, polyline_m) -> np.ndarray:
    """Distance of each point to a polyline (the nearest of its segments), by hand."""
    p = np.asarray(points_m, dtype=np.float64)
    q = np.asarray(polyline_m, dtype=np.float64)
    if len(q) == 1:
        return np.linalg.norm(p - q[0], axis=1)
    out = np.full(len(p), np.inf)
    for a, b in zip(q[:-1], q[1:]):
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
        out = np.minimum(out, np.linalg.norm(p - (a + t[:, None] * ab), axis=1))
    return out


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """One real run: the small city, seed 0, exact A*, one simulated day."""
    out = tmp_path_factory.mktemp("results")
    cfg = compose([*OVERRIDES, f"out={out}"])
    config = OmegaConf.to_container(cfg, resolve=True)
    run_experiment(resolve(cfg), config, ResultStore(out))
    return out


@pytest.fixture(scope="module")
def fire(results):
    return load_fire(results, "small", "astar", 0, 0)


@pytest.fixture(scope="module")
def city(fire):
    return build_city(resolve(compose(OVERRIDES)).city, 0)


def _args(results, out, **kw):
    base = ["--city", "small", "--planner", "astar", "--seed", "0", "--fire", "0", "--format", "plan", "--out", str(out)]
    for k, v in kw.items():
        flag = "--" + k.replace("_", "-")
        if flag in base:
            base[base.index(flag) + 1] = str(v)
        else:
            base += [flag, str(v)]
    return [str(results), *base]


def _legs(fire, frame, **kw):
    out = []
    for u, t in fire.trajectories.groupby("uav"):
        t = t.sort_values("t_s", kind="stable")
        out.append((t, leg_mission(t.t_s.to_numpy(), t[["x_m", "y_m", "z_m"]].to_numpy(), frame, uav=int(u), **kw)))
    return out


# -- the .plan file, field by field -------------------------------------------------


def test_plan_files_follow_the_qgc_format(results, fire, tmp_path):
    assert export_main(_args(results, tmp_path)) == 0
    files = sorted(tmp_path.glob("*.plan"))
    assert [f.name for f in files] == [f"small_astar_seed0_fire0_uav{u}.plan" for u in sorted(fire.trajectories.uav.unique())]
    frame = GeoFrame.of(resolve(compose(OVERRIDES)).city)
    for f in files:
        doc = json.loads(f.read_text())
        assert set(doc) == {"fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"}
        assert (doc["fileType"], doc["version"], doc["groundStation"]) == ("Plan", 1, "QGroundControl")
        assert doc["geoFence"] == {"circles": [], "polygons": [], "version": 2}
        assert doc["rallyPoints"] == {"points": [], "version": 2}
        m = doc["mission"]
        assert {"cruiseSpeed", "hoverSpeed", "firmwareType", "vehicleType", "plannedHomePosition", "items", "version"} <= set(m)
        assert m["cruiseSpeed"] == 23.0 and m["hoverSpeed"] == 23.0
        assert (m["firmwareType"], m["vehicleType"], m["version"]) == (3, 2, 2)  # ArduPilot, quadrotor
        home = m["plannedHomePosition"]
        assert len(home) == 3 and home[2] == pytest.approx(frame.alt_m)
        hx, hy, _ = frame.from_wgs84(home[0], home[1])
        uav = int(f.stem[-1])
        t0 = fire.trajectories[fire.trajectories.uav == uav].sort_values("t_s").iloc[0]
        assert float(np.hypot(hx - t0.x_m, hy - t0.y_m)) < 0.01  # home is the base column
        items = m["items"]
        for n, it in enumerate(items, start=1):
            assert set(it) == {"AMSLAltAboveTerrain", "Altitude", "AltitudeMode", "autoContinue", "command",
                               "doJumpId", "frame", "params", "type"}
            assert (it["type"], it["doJumpId"], it["autoContinue"], it["AltitudeMode"]) == ("SimpleItem", n, True, 1)
            assert it["frame"] == FRAME_GLOBAL_RELATIVE_ALT and len(it["params"]) == 7
            assert it["Altitude"] == it["params"][6]
        cmds = [it["command"] for it in items]
        assert cmds[0] == NAV_TAKEOFF and cmds[-1] == NAV_LAND
        station = [i for i, c in enumerate(cmds) if c == NAV_LOITER_TIME]
        assert len(station) == 1  # no hover-wait on this fire: only the stay on station
        assert items[station[0]]["params"][0] == fire.config["fleet"]["on_station_s"]
        assert set(cmds[1:-1]) <= {NAV_WAYPOINT, NAV_LOITER_TIME}
        assert items[-1]["params"][6] == 0.0 and items[0]["params"][6] > 0


def test_wpl_loads_in_pymavlink_with_the_right_items(results, fire, tmp_path):
    assert export_main(_args(results, tmp_path, format="wpl")) == 0
    frame = city_frame(fire.config["city"])
    legs = dict((int(leg.uav), leg) for _, leg in _legs(fire, frame, on_station_s=fire.config["fleet"]["on_station_s"]))
    for f in sorted(tmp_path.glob("*.waypoints")):
        assert f.read_text().startswith("QGC WPL 110\n")
        loader = mavwp.MAVWPLoader()
        n = loader.load(str(f))
        leg = legs[int(f.stem[-1])]
        assert n == loader.count() == len(leg.items) + 1  # home first
        home = loader.wp(0)
        assert (home.command, home.frame) == (NAV_WAYPOINT, 0) and home.z == pytest.approx(frame.alt_m)
        for k, it in enumerate(leg.items, start=1):
            w = loader.wp(k)
            assert (w.seq, w.command, w.frame) == (k, it.command, it.frame)
            assert w.z == pytest.approx(it.alt_m, abs=1e-3)
            assert w.param1 == pytest.approx(it.param1, abs=1e-3)
        assert loader.wp(1).command == NAV_TAKEOFF and loader.wp(n - 1).command == NAV_LAND


def test_waypoints_round_trip_through_both_formats_within_half_a_metre(results, fire, tmp_path):
    frame = city_frame(fire.config["city"])
    for _, leg in _legs(fire, frame):
        want = np.array([[it.x_m, it.y_m, it.z_m] for it in leg.items])
        doc = json.loads(plan_text(leg, cruise_mps=23.0, hover_mps=23.0))
        got_plan = np.array([it["params"][4:7] for it in doc["mission"]["items"]])
        path = tmp_path / f"u{leg.uav}.waypoints"
        path.write_text(wpl_text(leg))
        loader = mavwp.MAVWPLoader()
        loader.load(str(path))
        got_wpl = np.array([[loader.wp(k).x, loader.wp(k).y, loader.wp(k).z] for k in range(1, loader.count())])
        for got in (got_plan, got_wpl):
            x, y, z = frame.from_wgs84(got[:, 0], got[:, 1])
            err = np.sqrt((x - want[:, 0]) ** 2 + (y - want[:, 1]) ** 2 + (got[:, 2] - want[:, 2]) ** 2)
            assert err.max() < 0.5


def test_thinned_path_stays_within_tolerance_and_clear_of_buildings(fire, city):
    frame = city_frame(fire.config["city"])
    obstacles = city.obstacle_grid()
    for tol in (0.5, 1.0, 3.0):
        for t, leg in _legs(fire, frame, tolerance_m=tol):
            flown = t[["x_m", "y_m", "z_m"]].to_numpy()
            route = flown[np.flatnonzero(np.linalg.norm(flown[:, :2] - flown[0, :2], axis=1) > 1e-6)[0] - 1:]
            thin = leg.thinned_m
            assert len(thin) < len(route) / 3  # it thins
            assert polyline_distance_m(route, thin).max() <= tol + 1e-9
            # every point of the waypoints' straight legs, every 0.5 m
            s = np.concatenate([np.linspace(thin[k], thin[k + 1], max(2, int(np.linalg.norm(thin[k + 1] - thin[k]) / 0.5)))
                                for k in range(len(thin) - 1)])
            assert polyline_distance_m(s, route).max() <= tol + 1e-6
            vox = obstacles.world_to_voxel(s)
            assert not (obstacles.occ[vox[:, 2], vox[:, 1], vox[:, 0]] == BUILDING).any()


def test_hover_waits_become_loiter_items_with_their_duration():
    # base (0,0), climb to 20 m, out east with a 7.5 s hover at x=40, to the station at x=80
    pts = np.array([[0, 0, 2.5], [0, 0, 20], [20, 0, 20], [40, 0, 20], [40, 0, 20], [60, 0, 20.2], [80, 0, 20]], float)
    t = np.array([0, 3, 4, 5, 12.5, 13.5, 14.5])
    leg = leg_mission(t, pts, GeoFrame(60.0, 25.0, 10.0), on_station_s=30.0)
    cmds = [(it.command, it.param1, it.x_m) for it in leg.items]
    assert cmds[:4] == [(NAV_TAKEOFF, 0.0, 0.0), (NAV_LOITER_TIME, 7.5, 40.0), (NAV_LOITER_TIME, 30.0, 80.0),
                        (NAV_WAYPOINT, 0.0, 40.0)]
    assert leg.items[0].z_m == 20.0 and leg.items[-1].command == NAV_LAND
    assert leg.thinned_m[:, 0].tolist() == [0.0, 40.0, 80.0]  # 20 m and 60 m dropped within 1 m
    rtl = leg_mission(t, pts, GeoFrame(60.0, 25.0, 10.0), return_mode="rtl")
    assert rtl.items[-1].command == NAV_RETURN_TO_LAUNCH and rtl.items[-2].command == NAV_WAYPOINT


def test_douglas_peucker_keeps_the_tolerance_and_the_pinned_points():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = np.cumsum(rng.normal(0, 2, (200, 3)), axis=0)
        keep = rng.random(200) < 0.02
        for tol in (0.1, 1.0, 5.0):
            idx = douglas_peucker(p, tol, keep=keep)
            assert idx[0] == 0 and idx[-1] == 199 and set(np.flatnonzero(keep)) <= set(idx)
            assert polyline_distance_m(p, p[idx]).max() <= tol + 1e-9
    line = np.column_stack([np.linspace(0, 100, 50), np.zeros(50), np.full(50, 30.0)])
    assert douglas_peucker(line, 0.01).tolist() == [0, 49]
    with pytest.raises(ValueError, match="tolerance_m"):
        douglas_peucker(line, 0.0)


# -- bad input: exit 2, a message naming what is there, nothing written -----------------


@pytest.mark.parametrize("kw,needle", [
    ({"city": "dual"}, "cities: small"), ({"planner": "rrt_star"}, "planners for city small: astar"),
    ({"seed": 7}, "seeds for small / astar: 0"), ({"fire": 99}, "holds fires: 0"),
    ({"uav": 5}, "UAVs: 0, 1"), ({"tolerance_m": 0}, "--tolerance-m"),
])
def test_absent_or_bad_selection_exits_2_and_writes_nothing(results, tmp_path, capsys, kw, needle):
    out = tmp_path / "missions"
    assert export_main(_args(results, out, **kw)) == 2
    err = capsys.readouterr().err
    assert needle in err and err.startswith("error: ")
    assert not out.exists()


def test_not_a_results_dir_or_an_output_file_exits_2(results, tmp_path, capsys):
    assert export_main(_args(tmp_path / "nowhere", tmp_path / "o")) == 2
    assert "RESULTS" in capsys.readouterr().err
    f = tmp_path / "taken"
    f.write_text("x")
    assert export_main(_args(results, f)) == 2
    assert "--out" in capsys.readouterr().err and f.read_text() == "x"
    with pytest.raises(SystemExit) as e:
        export_main(_args(results, tmp_path / "o", format="kml"))
    assert e.value.code == 2


@pytest.mark.parametrize("key,value", [("origin_lat_deg", 95.0), ("origin_lon_deg", -181.0)])
def test_an_origin_off_the_earth_in_the_results_exits_2(results, tmp_path, capsys, key, value):
    bad = tmp_path / "res"
    shutil.copytree(results, bad)
    man = next((bad / "_runs").glob("*.json"))
    doc = json.loads(man.read_text())
    doc["config"]["city"][key] = value
    man.write_text(json.dumps(doc))
    out = tmp_path / "o"
    assert export_main(_args(bad, out)) == 2
    assert f"city.{key}" in capsys.readouterr().err and not out.exists()
    with pytest.raises(ConfigError, match=key):
        city_frame({**doc["config"]["city"]})


def test_unflown_fire_is_refused_naming_its_status(results, tmp_path, capsys):
    bad = tmp_path / "res"
    shutil.copytree(results, bad)
    run = json.loads(next((bad / "_runs").glob("*.json")).read_text())
    tpath = bad / run["files"]["trajectories"]
    t = pq.read_table(tpath)
    pq.write_table(t.filter(pc.not_equal(t["fire_id"], 0)), tpath)  # same schema, fire 0's rows gone
    # an intact run whose fire has no flown trajectory: the manifest records the new file
    from uavfire.results import file_digest

    man = next((bad / "_runs").glob("*.json"))
    rec = json.loads(man.read_text())
    rec["digests"]["trajectories"] = file_digest(tpath)
    man.write_text(json.dumps(rec))
    assert export_main(_args(bad, tmp_path / "o")) == 2
    assert "no flown trajectory" in capsys.readouterr().err


def test_module_entry_point(results, tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "uavfire.export", *_args(results, tmp_path / "o", format="wpl", uav=1)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert [p.name for p in (tmp_path / "o").iterdir()] == ["small_astar_seed0_fire0_uav1.waypoints"]
