"""The independent checker: vs a brute-force reference, vs its numpy formulation (bit for bit),
and the ``python -m uavfire.check`` CLI."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from naive_fleet import naive_min_separation, numpy_check_separation
from uavfire import schema
from uavfire.check import main
from uavfire.fleet import FleetConfig, check_separation, plan_fleet
from uavfire.grid import VoxelGrid
from uavfire.planners.astar import AStar
from uavfire.results import ResultStore
from uavfire.uav import UAVSpec


@pytest.mark.parametrize("seed", range(5))
def test_check_separation_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    trajs = []
    for _ in range(3):
        n = rng.integers(2, 6)
        t = np.cumsum(rng.uniform(0.3, 2.0, n)) + rng.uniform(0, 2)
        p = rng.uniform(0, 30, (n, 3))
        trajs.append((t, p))
    best = naive_min_separation(trajs, dt=0.002)
    for d_min in (best - 0.5, best + 0.5):
        if d_min <= 0:
            continue
        viol = check_separation(trajs, d_min)
        assert bool(viol) == (best < d_min)
        if viol:
            # exact closest approach: never above the sampled one, and close to it
            got = min(v.value_m for v in viol)
            assert best - 0.3 <= got <= best + 1e-9


def test_a_head_on_pass_is_caught_even_between_samples():
    # two UAVs swap places through one point at 23 m/s; the crossing is at t = 1.0521...
    t = np.array([0.0, 2.0 + 1 / 19])
    a = (t, np.array([[0.0, 0, 10], [48.4, 0, 10]]))
    b = (t, np.array([[48.4, 0, 10], [0.0, 0, 10]]))
    viol = check_separation([a, b], 5.0)
    assert len(viol) == 1 and viol[0].kind == "separation" and viol[0].value_m < 2.5


@pytest.mark.parametrize("seed", range(6))
def test_obstacle_contact_time_and_place_match_a_sampled_walk(seed):
    """A random polyline through a random city: the checker reports its first sample (every
    tenth of a cell along each segment) in a non-free voxel, at the time interpolated along
    the arc -- as a plain walk over the segments finds it."""
    rng = np.random.default_rng(seed)
    occ = (rng.random((4, 8, 8)) < 0.1).astype(np.uint8)
    grid = VoxelGrid(occ, 5.0)
    p = rng.uniform(0.5, 39.5, (12, 3))
    p[:, 2] = rng.uniform(0.5, 19.5, 12)
    t = np.cumsum(rng.uniform(0.5, 2.0, 12))
    first = None
    arc = 0.0
    for k in range(len(p) - 1):
        seg = p[k + 1] - p[k]
        m = max(1, int(np.ceil(np.linalg.norm(seg) / 0.5)))
        for i in range(0 if k == 0 else 1, m + 1):
            q = p[k] + (i / m) * seg
            x, y, z = (int(c) for c in np.floor(q / 5.0))
            if occ[z, y, x] != 0:
                first = (q, t[k] + (t[k + 1] - t[k]) * (i / m))
                break
        if first is not None:
            break
        arc += np.linalg.norm(seg)
    viol = check_separation([(t, p)], 5.0, grid)
    if first is None:
        assert viol == []
    else:
        (v,) = viol
        assert v.kind == "obstacle"
        np.testing.assert_allclose([v.x_m, v.y_m, v.z_m], first[0], atol=1e-9)
        assert v.t_s == pytest.approx(first[1], abs=1e-6)


def test_obstacle_contact_is_caught():
    occ = np.zeros((3, 5, 5), np.uint8)
    occ[:, 2, 2] = 1
    grid = VoxelGrid(occ, 5.0)
    through = (np.array([0.0, 1.0]), np.array([[2.5, 12.5, 7.5], [22.5, 12.5, 7.5]]))
    around = (np.array([0.0, 1.0]), np.array([[2.5, 2.5, 7.5], [22.5, 2.5, 7.5]]))
    viol = check_separation([through], 5.0, grid)
    assert [v.kind for v in viol] == ["obstacle"] and viol[0].value_m == 1
    assert check_separation([around], 5.0, grid) == []


# -- the kernels against the numpy formulation they replaced (tests/naive_fleet.py) -----------


def _bits(viol):
    """Violations as tuples, floats by their bits (so -0.0 != 0.0 and any last-ulp change shows)."""
    rows = [dataclasses.astuple(v) if dataclasses.is_dataclass(v) else tuple(v) for v in viol]
    return [tuple(x.hex() if isinstance(x, float) else x for x in r) for r in rows]


def _same_as_numpy(trajs, d_min, grid=None, **kw):
    got = check_separation(trajs, d_min, grid, **kw)
    assert _bits(got) == _bits(numpy_check_separation(trajs, d_min, grid, **kw))
    return got


def _random_trajectory(rng, box_m=40.0):
    """Times with repeats (instant hops, hovers), points with repeats (waits), sometimes one point."""
    n = int(rng.choice([1, 2, 3, 8, 30]))
    dt = rng.uniform(0.0, 2.0, n) * (rng.random(n) > 0.2)  # some steps of zero time
    t = rng.uniform(0.0, 6.0) + np.cumsum(dt)
    if rng.random() < 0.3:
        t = np.round(t * 10) / 10  # on the 0.1 s grid: waypoint times that coincide with samples
    p = rng.uniform(0.0, box_m, (n, 3))
    rep = rng.random(n) < 0.2  # repeated points: waits
    rep[0] = False
    for k in np.flatnonzero(rep):
        p[k] = p[k - 1]
    return t, p


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_separation_kernel_matches_the_numpy_formulation_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    trajs = [_random_trajectory(rng) for _ in range(int(rng.integers(2, 6)))]
    kw = {}
    if rng.random() < 0.5:
        kw["hold_s"] = float(rng.choice([0.0, rng.uniform(0.0, 5.0), np.inf]))
    if rng.random() < 0.3:
        kw["end_s"] = float(rng.uniform(0.0, 20.0))  # may end before some UAVs start or finish
    if rng.random() < 0.3:
        kw["dt_s"] = float(rng.uniform(0.01, 0.1))
    # a limit around the pairs' distances: some pairs pass, some do not
    viol = _same_as_numpy(trajs, float(rng.uniform(1.0, 40.0)), **kw)
    assert all(v.kind == "separation" for v in viol)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_a_crossing_between_time_samples_matches_bit_for_bit(seed):
    """Fast passes whose closest approach falls between samples (and off the waypoint times)."""
    rng = np.random.default_rng(seed)
    trajs = []
    for _ in range(int(rng.integers(2, 5))):
        c = np.array([20.0, 20.0, 10.0]) + rng.normal(0.0, 1.5, 3)  # all pass near one point
        v = rng.normal(0.0, 1.0, 3)
        v *= rng.uniform(10.0, 23.0) / np.linalg.norm(v)
        t_c = 5.0 + rng.uniform(-0.05, 0.05)
        t = np.array([t_c - 2.0, t_c + 2.0]) + rng.uniform(0, 0.1)
        trajs.append((t, np.stack([c - 2.0 * v, c + 2.0 * v])))
    viol = _same_as_numpy(trajs, 5.0, hold_s=0.0)
    assert viol or naive_min_separation(trajs, dt=0.002) >= 5.0 - 0.1


def test_separation_edge_cases_match_bit_for_bit():
    t2 = np.array([0.0, 2.0 + 1 / 19])
    head_on = [(t2, np.array([[0.0, 0, 10], [48.4, 0, 10]])), (t2, np.array([[48.4, 0, 10], [0.0, 0, 10]]))]
    assert _same_as_numpy(head_on, 5.0)
    one = (np.array([3.0]), np.array([[10.0, 0, 10]]))  # a single point: on station from t = 3 s
    passing = (np.array([0.0, 1.0, 1.0, 4.0]), np.array([[0.0, 0, 10], [5.0, 0, 10], [6.0, 0, 10], [12.0, 0, 10]]))
    assert _same_as_numpy([one, passing], 5.0)
    assert _same_as_numpy([one, one], 5.0)  # two single points at the same place and time
    assert _same_as_numpy([one, passing], 5.0, end_s=1.0) == []  # ends before the station is taken
    late = (np.array([50.0, 51.0]), np.array([[30.0, 0, 10], [12.0, 0, 10]]))
    for hold in (np.inf, 0.0, 10.0, 60.0):
        _same_as_numpy([passing, late, one], 5.0, hold_s=hold)
    same_t = (np.array([2.0, 2.0, 2.0]), np.array([[0.0, 0, 10], [3.0, 0, 10], [6.0, 0, 10]]))  # one instant
    _same_as_numpy([same_t, passing], 5.0)
    _same_as_numpy([same_t, passing], 5.0, dt_s=0.03)


def _random_city(rng):
    nz, ny, nx = (int(c) for c in rng.integers(2, 9, 3))
    occ = (rng.random((nz, ny, nx)) < rng.uniform(0.0, 0.3)).astype(np.uint8)
    occ[rng.random(occ.shape) < 0.05] = 2  # some no-fly voxels
    cell_m = float(rng.choice([5.0, 2.5, 3.7]))
    origin_m = tuple(rng.choice([0.0, -12.3, 101.25], 3))
    return VoxelGrid(occ, cell_m, origin_m)


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_obstacle_kernel_matches_the_numpy_formulation_bit_for_bit(seed):
    """Random polylines in random grids: inside, touching buildings, leaving the grid (code 2),
    waits (zero-length segments), single points, sub-step segments."""
    rng = np.random.default_rng(seed)
    grid = _random_city(rng)
    lo = np.asarray(grid.origin_m)
    hi = lo + np.array([grid.nx, grid.ny, grid.nz]) * grid.cell_m
    trajs = []
    for _ in range(int(rng.integers(1, 4))):
        t, p = _random_trajectory(rng)
        margin = rng.choice([0.0, 0.1, 0.3])  # sometimes out of the grid
        p = lo - margin * (hi - lo) + p / 40.0 * (1 + 2 * margin) * (hi - lo)
        if rng.random() < 0.3:  # a voxel-centre path, as the grid trajectories are
            p = lo + (np.floor((p - lo) / grid.cell_m) + 0.5) * grid.cell_m
        if rng.random() < 0.2 and len(p) > 1:  # short segments, shorter than one sample step
            p[1:] = p[:1] + (p[1:] - p[:1]) * 1e-3
        trajs.append((t, p))
    kw = {"hold_s": 0.0} if rng.random() < 0.5 else {}
    _same_as_numpy(trajs, float(rng.uniform(1.0, 20.0)), grid, **kw)


def test_obstacle_edge_cases_match_bit_for_bit():
    occ = np.zeros((3, 5, 5), np.uint8)
    occ[:, 2, 2] = 1
    occ[2, 4, 4] = 2
    grid = VoxelGrid(occ, 5.0)
    t1 = np.array([4.0])
    cases = [
        (t1, np.array([[12.5, 12.5, 7.5]])),  # one point inside a building
        (t1, np.array([[-0.5, 12.5, 7.5]])),  # one point outside the grid
        (t1, np.array([[2.5, 2.5, 2.5]])),  # one free point
        (np.array([0.0, 1.0]), np.array([[2.5, 12.5, 7.5], [22.5, 12.5, 7.5]])),  # through the building
        (np.array([0.0, 1.0]), np.array([[10.0, 10.0, 5.0], [15.0, 15.0, 10.0]])),  # along its faces
        (np.array([0.0, 1.0, 1.0, 3.0]), np.array([[2.5, 2.5, 12.5], [22.4, 22.4, 12.5], [22.4, 22.4, 12.5],
                                                     [30.0, 22.4, 12.5]])),  # no-fly, then out of the grid
        (np.array([0.0, 0.0, 2.0]), np.array([[2.5, 12.5, 7.5], [2.5, 12.5, 7.5], [12.5, 12.5, 7.5]])),  # duplicates
    ]
    for traj in cases:
        _same_as_numpy([traj], 5.0, grid)
    assert len(_same_as_numpy(cases, 5.0, grid)) >= 5  # all at once: obstacles then pairs, in order


def test_planned_fleet_checks_match_bit_for_bit():
    """Grid and smoothed fleet trajectories as plan_fleet checks them, in a city with buildings."""
    occ = np.zeros((8, 30, 30), np.uint8)
    occ[:5, 10:14, 8:20] = 1
    grid = VoxelGrid(occ, 5.0)
    uav = UAVSpec()
    r = plan_fleet(grid, (2, 2, 0), (25, 25, 4), uav, FleetConfig(size=4, launch_interval_s=0.0), AStar())
    assert r.ok, r.message
    for smoothed in (False, True):
        trajs = [lg.trajectory(grid, uav, smoothed=smoothed) for lg in r.legs]
        for d_min in (5.0, 30.0):  # 30 m: the fleet is too close, by design of the test
            for hold in (np.inf, 0.0):
                _same_as_numpy(trajs, d_min, grid, hold_s=hold)


def _store(tmp_path, trajectories: pd.DataFrame, d_min=5.0, returns=False):
    store = ResultStore(tmp_path)
    config = {"seed": 0, "fleet": {"d_min_m": d_min, **({"on_station_s": 600.0, "reserve_returns": True} if returns else {})}}
    store.write_run("abc", config, "small", "astar", {
        "missions": schema.frame("missions", {"fire_id": [0]}, fill=True),
        "legs": schema.frame("legs", {"fire_id": [0]}, fill=True),
        "trajectories": schema.frame("trajectories", trajectories, fill=True),
        "leg_traces": schema.frame("leg_traces"),
    })
    return tmp_path


def _frame(trajs, smoothed=False):
    rows = []
    for u, (t, p) in enumerate(trajs):
        rows.append(pd.DataFrame({"run_id": "abc", "seed": 0, "fire_id": 0, "uav": u, "smoothed": smoothed,
                                  "t_s": t, "x_m": p[:, 0], "y_m": p[:, 1], "z_m": p[:, 2]}))
    return pd.concat(rows, ignore_index=True)


def test_cli_exit_codes(tmp_path, capsys):
    t = np.array([0.0, 2.0])
    close = [(t, np.array([[0.0, 0, 10], [40, 0, 10]])), (t, np.array([[0.0, 3, 10], [40, 3, 10]]))]
    far = [(t, np.array([[0.0, 0, 10], [40, 0, 10]])), (t, np.array([[0.0, 30, 10], [40, 30, 10]]))]
    bad = _store(tmp_path / "bad", _frame(close))
    assert main([str(bad), "--no-obstacles"]) == 1
    out = capsys.readouterr().out
    assert "separation" in out and "1 violation" in out
    good = _store(tmp_path / "good", _frame(far))
    assert main([str(good), "--no-obstacles"]) == 0
    assert main([str(good), "--no-obstacles", "--d-min-m", "40"]) == 1  # override wins
    (tmp_path / "empty").mkdir()
    assert main([str(tmp_path / "empty")]) == 2
    assert main([str(tmp_path / "missing")]) == 2
    assert main([str(good), "--dt-s", "0.5"]) == 2
    assert "no complete runs" in capsys.readouterr().err


def test_cli_on_a_planned_fleet(tmp_path):
    """Fleet trajectories (grid and smoothed) as the experiment loop would save them pass the CLI."""
    grid = VoxelGrid(np.zeros((8, 30, 30), np.uint8), 5.0)
    uav = UAVSpec()
    r = plan_fleet(grid, (2, 2, 0), (25, 25, 4), uav, FleetConfig(size=4, launch_interval_s=0.0), AStar())
    assert r.ok, r.message
    df = r.trajectories_frame(grid, uav).assign(run_id="abc", seed=0, fire_id=0)
    assert df["smoothed"].any() and (~df["smoothed"]).any()
    root = _store(tmp_path, df, returns=True)  # the trajectories end with the reserved return flights
    proc = subprocess.run([sys.executable, "-m", "uavfire.check", str(root), "--no-obstacles"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "checked 2 trajectory sets: 0 violation(s)" in proc.stdout


def test_cli_rebuilds_the_grid_for_obstacle_contact(tmp_path, movingai_dir):
    from uavfire.io.movingai import read_map

    path = movingai_dir / "arena.map"
    grid = read_map(path)
    occ = grid.occ[0]
    y, x = np.argwhere(occ != 0)[0]
    fy, fx = np.argwhere(occ == 0)[0]
    wall = grid.voxel_to_world(np.array([[x, y, 0]]))[0]
    free = grid.voxel_to_world(np.array([[fx, fy, 0]]))[0]
    t = np.array([0.0, 1.0])
    for pts, expect in ((np.stack([free, free]), 0), (np.stack([free, wall]), 1)):
        root = tmp_path / f"run{expect}"
        store = ResultStore(root)
        store.write_run("abc", {"seed": 0, "map": str(path)}, "map-arena", "astar", {
            "missions": schema.frame("missions", {"fire_id": [0]}, fill=True),
            "legs": schema.frame("legs", {"fire_id": [0]}, fill=True),
            "trajectories": schema.frame("trajectories", _frame([(t, pts)]), fill=True),
            "leg_traces": schema.frame("leg_traces"),
        })
        assert main([str(root)]) == expect


def test_a_uav_leaves_the_airspace_after_its_time_on_station():
    a = (np.array([0.0, 1.0]), np.array([[0.0, 0, 10], [10.0, 0, 10]]))
    b = (np.array([50.0, 51.0]), np.array([[30.0, 0, 10], [12.0, 0, 10]]))  # arrives 2 m from a's station
    assert check_separation([a, b], 5.0)  # a on station for good: b comes too close
    assert check_separation([a, b], 5.0, hold_s=10.0) == []  # a left at t = 11 s
    assert check_separation([a, b], 5.0, hold_s=60.0)


def test_cli_checks_missions_that_overlap_in_time_together(tmp_path, capsys):
    def rows(fire, t0, xs):
        return pd.DataFrame({"run_id": "r", "seed": 0, "fire_id": fire, "uav": 0, "smoothed": False,
                             "t_s": [t0, t0 + 1.0], "x_m": xs, "y_m": 0.0, "z_m": 10.0})

    store = ResultStore(tmp_path)
    traj = pd.concat([rows(0, 0.0, [0.0, 10.0]), rows(1, 50.0, [30.0, 12.0]), rows(2, 5000.0, [30.0, 11.0])])
    cfg = {"fleet": {"d_min_m": 5.0, "on_station_s": 100.0}}
    store.write_run("r", cfg, "small", "astar", {
        "missions": schema.frame("missions", {"run_id": ["r"], "fire_id": [0]}, fill=True),
        "legs": schema.frame("legs", {"run_id": ["r"], "fire_id": [0]}, fill=True),
        "trajectories": schema.frame("trajectories", traj, fill=True), "leg_traces": schema.frame("leg_traces")})
    assert main([str(tmp_path), "--no-obstacles"]) == 1
    out = capsys.readouterr().out
    # fire 1 arrives while fire 0's UAV is still on station; fire 2 comes long after it left
    assert "fire 0 uav 0 fire 1 uav 0" in out and "fire 2" not in out
    assert "checked 2 trajectory sets: 1 violation(s)" in out


def test_non_finite_trajectories_are_refused():
    t = np.array([0.0, 1.0])
    p = np.array([[0.0, 0.0, 10.0], [5.0, 0.0, 10.0]])
    for bad_t, bad_p in ((np.array([0.0, np.nan]), p), (t, np.where(p == 5.0, np.inf, p))):
        with pytest.raises(ValueError, match="finite"):
            check_separation([(bad_t, bad_p), (t, p + 20.0)], 5.0)
