"""Multirun sweeps end to end: smoke sweep, crash and resume, reproducibility across processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd

from uavfire.results import ResultStore

def untimed(df):
    """Drop the wall-time columns (the only ones allowed to differ between identical runs)."""
    return df.drop(columns=[c for c in df.columns if c.endswith("runtime_s")])


def bench(*args, cwd, **kw):
    return subprocess.run([sys.executable, "-m", "uavfire.bench", *args], capture_output=True, text=True, cwd=cwd,
                          **kw)


def test_smoke_sweep_runs_every_job(tmp_path):
    p = bench("--multirun", "experiment=smoke", f"out={tmp_path}", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "sweep: every job completed" in p.stdout
    store = ResultStore(tmp_path)
    assert len(store.runs()) == 2
    m = store.load("missions")
    assert set(m["seed"]) == {0, 1} and (m["status"] == "ok").all()
    assert len(list((tmp_path / "cities" / "city=small").glob("seed-*.parquet"))) == 2


def test_a_failing_job_does_not_stop_the_others(tmp_path):
    p = bench("--multirun", "experiment=smoke", "seed=0", "days=1,-1", f"out={tmp_path}", cwd=tmp_path)
    assert p.returncode == 1
    assert "sweep: 1 job(s) failed" in p.stderr and "days=-1.0 is not allowed" in p.stderr
    assert len(ResultStore(tmp_path).runs()) == 1


def test_bad_base_config_stops_the_sweep_before_any_job(tmp_path):
    p = bench("--multirun", "experiment=smoke", "reps=0", f"out={tmp_path / 'res'}", cwd=tmp_path)
    assert p.returncode == 2 and "reps=0 is not allowed" in p.stderr
    assert not (tmp_path / "res").exists()


def test_killed_sweep_resumes_without_duplicates(tmp_path):
    out = tmp_path / "res"
    args = ["--multirun", "city=small", "planner=astar", "reps=1", "days=7", "seed=0,1,2,3,4,5", f"out={out}"]
    proc = subprocess.Popen([sys.executable, "-m", "uavfire.bench", *args], cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    runs = out / "_runs"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if runs.is_dir() and len(list(runs.glob("*.json"))) >= 2:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = len(list(runs.glob("*.json")))
    assert 1 <= done_before < 6, "the sweep should have been killed mid-way"
    p = bench(*args, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.count("1 already present") == done_before
    store = ResultStore(out)
    m = store.load("missions")
    assert len(store.runs()) == 6 and set(m["seed"]) == set(range(6))
    assert not m.duplicated(["seed", "fire_id"]).any()
    # every visible file belongs to a complete run
    listed = {f for r in store.runs() for f in r["files"].values()}
    visible = {str(f.relative_to(out)) for t in ("missions", "legs", "trajectories") for f in (out / t).rglob("*.parquet")
               if not f.name.startswith(".")}
    assert visible == listed
    # and the resumed rows equal an uninterrupted run's
    ref = tmp_path / "ref"
    assert bench(*args[:-1], f"out={ref}", cwd=tmp_path).returncode == 0
    a = untimed(m).sort_values(["seed", "fire_id"]).reset_index(drop=True)
    b = untimed(ResultStore(ref).load("missions")).sort_values(["seed", "fire_id"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)


def test_same_config_same_rows_across_processes(tmp_path):
    outs = [tmp_path / "a", tmp_path / "b"]
    for i, out in enumerate(outs):
        env = {**os.environ, "PYTHONHASHSEED": str(i + 1)}
        p = bench("city=dual", "planner=astar", "seed=4", "reps=1", "days=2", f"out={out}", cwd=tmp_path, env=env)
        assert p.returncode == 0, p.stderr
    for table in ("missions", "legs", "trajectories"):
        a, b = (untimed(ResultStore(o).load(table)) for o in outs)
        assert len(a) > 0
        pd.testing.assert_frame_equal(a, b)
    ca = pd.read_parquet(next((outs[0] / "cities").rglob("*.parquet")))
    cb = pd.read_parquet(next((outs[1] / "cities").rglob("*.parquet")))
    pd.testing.assert_frame_equal(ca, cb)
