"""What is flown keeps eq. 11-14, and a flown trajectory that breaks them is a status."""

import math

import numpy as np
import pandas as pd
import pytest

from uavfire.metrics import Violation
from uavfire.mission import densify_m, vertical_part, violation_message


def _run(tmp_path, *overrides):
    import subprocess
    import sys

    out = tmp_path / "res"
    cmd = [sys.executable, "-m", "uavfire.bench", "city=small", "reps=1", "days=2", f"out={out}", *overrides]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return (pd.read_parquet(out / "missions"), pd.read_parquet(out / "legs"), pd.read_parquet(out / "trajectories"))


@pytest.mark.slow
@pytest.mark.parametrize("planner", ["astar", "improved_astar"])
def test_flown_trajectories_keep_pitch_and_yaw_and_vertical_only_in_exempt_columns(tmp_path, planner):
    missions, legs, traj = _run(tmp_path, f"planner={planner}")
    assert len(missions) and (missions["status"] == "ok").mean() >= 0.99
    ok = legs[legs["status"] == "ok"]
    assert (ok[["pitch_violations", "yaw_violations", "clearance_violations", "altitude_violations"]] == 0).all().all()
    flown = traj[traj["smoothed"]]  # smoothed=True rows are what flies (docs/results.md)
    assert len(flown)
    for (fire, uav), t in flown.groupby(["fire_id", "uav"]):
        p = t.sort_values("t_s")[["x_m", "y_m", "z_m"]].to_numpy()
        d = np.diff(p, axis=0)
        h = np.hypot(d[:, 0], d[:, 1])
        moving = (h > 1e-6)
        pitch = np.degrees(np.arctan2(np.abs(d[moving, 2]), h[moving]))
        assert pitch.max(initial=0.0) <= 30.0 + 1e-6, (fire, uav)
        vert = ~moving & (np.abs(d[:, 2]) > 1e-9)
        # vertical only above the base (first point) or in the station's column (the goal
        # voxel's; a sortie with its reserved return ends back at the base)
        g = legs[(legs["fire_id"] == fire) & (legs["uav"] == uav)].iloc[0]
        station = tuple(np.round((np.array([g["goal_x"], g["goal_y"]], dtype=float) + 0.5) * 5.0, 6))
        cols = {tuple(np.round(p[0, :2], 6)), station}
        for i in np.flatnonzero(vert):
            assert tuple(np.round(p[i, :2], 6)) in cols, (fire, uav, i)
    assert (ok["vertical_m"] >= 0).all() and (ok["vertical_s"] >= 0).all()


@pytest.mark.slow
def test_a_broken_limit_is_a_constraint_violation_named_and_excluded_from_costs(tmp_path):
    # without the D_min inflation the planner hugs the facades: eq. 12 breaks on what flies
    missions, legs, _ = _run(tmp_path, "planner=astar", "fleet.inflate=false")
    bad = missions[missions["status"] == "constraint_violation"]
    assert len(bad) >= 1
    assert bad["message"].str.contains(r"clearance \(eq\. 12\) [0-9.]+ m < limit 5\.00 m at segment \d+ of uav \d").all()
    assert bad["length_m"].isna().all() and bad["arrival_s"].isna().all()  # never scored as ok
    assert (legs.loc[legs["status"] == "constraint_violation", "clearance_violations"] > 0).all()


def test_violation_message_names_the_kind_value_limit_segment_and_uav():
    msg = violation_message(2, (7, Violation("pitch", 7, 35.26, 30.0)))
    assert msg == "pitch (eq. 13) 35.26 deg > limit 30.00 deg at segment 7 of uav 2"
    assert "clearance (eq. 12) 3.10 m < limit 5.00 m" in violation_message(0, (1, Violation("clearance", 1, 3.1, 5.0)))


def test_densify_keeps_the_polyline_and_bounds_the_spacing():
    p = np.array([[0.0, 0, 0], [10, 0, 0], [10, 3, 4]])
    d = densify_m(p, 0.5)
    steps = np.sqrt((np.diff(d, axis=0) ** 2).sum(axis=1))
    assert steps.max() <= 0.5 + 1e-12 and math.isclose(steps.sum(), 15.0)
    assert np.allclose(d[0], p[0]) and np.allclose(d[-1], p[-1]) and any(np.allclose(q, p[1]) for q in d)


def test_vertical_part_sums_only_vertical_segments():
    p = np.array([[0.0, 0, 0], [0, 0, 10], [20, 0, 10], [20, 0, 4]])
    t = np.array([0.0, 2.0, 3.0, 4.5])
    assert vertical_part(p, t) == (16.0, 3.5)
