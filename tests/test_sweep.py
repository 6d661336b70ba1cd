"""Multirun sweeps end to end: smoke sweep, crash and resume, reproducibility across processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd

from uavfire.results import RUN_TABLES, ResultStore

def untimed(df):
    """Drop the wall-time columns (the only ones allowed to differ between identical runs)."""
    return df.drop(columns=[c for c in df.columns if c.endswith("runtime_s")])


def bench(*args, cwd, **kw):
    return subprocess.run([sys.executable, "-m", "uavfire.bench", *args], capture_output=True, text=True, cwd=cwd,
                          **kw)


def test_smoke_sweep_runs_every_job_and_the_report(tmp_path):
    p = bench("--multirun", "experiment=smoke", f"out={tmp_path}", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "sweep: every job completed" in p.stdout
    store = ResultStore(tmp_path)
    assert len(store.runs()) == 10
    m = store.load("missions")
    planners = {"astar", "improved_astar", "weighted_astar", "rrt_star", "apf"}
    assert set(m["seed"]) == {0, 1} and set(m["planner"]) == planners
    # every planner saw the same fires (common random numbers)
    fires = m.groupby("planner").apply(lambda g: sorted(zip(g.seed, g.fire_id, g.time_s)), include_groups=False)
    assert all(f == fires.iloc[0] for f in fires)
    assert (m[m.planner.isin(["astar", "improved_astar", "weighted_astar"])]["status"] == "ok").all()
    # every planner keeps pitch, yaw and clearance by construction (issue 10): none flies a violation
    # (RRT* may still time out in its wall-clock budget on a loaded machine: a status of its own)
    assert not (m["status"] == "constraint_violation").any(), m.loc[m.status == "constraint_violation", "message"]
    # a mission that is not ok says why, with a status of its own (never a silent drop)
    bad = m[m["status"] != "ok"]
    assert bad["status"].isin(["constraint_violation", "timeout", "unreachable", "infeasible"]).all()
    assert (bad["message"].str.len() > 0).all()
    # the cities are written once per (city, seed), whichever planners ran
    assert len(list((tmp_path / "cities" / "city=small").glob("seed-*.parquet"))) == 2
    r = subprocess.run([sys.executable, "-m", "uavfire.report", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    t2 = pd.read_csv(tmp_path / "report" / "table2_total_cost.csv").set_index("label")
    # every planner config has a row; only ok missions enter its costs (a constraint violation is excluded)
    assert set(t2.index) == planners and set(t2["group"]) == {"small"}
    assert t2.loc["astar", "length_ratio"] == 1.0
    assert t2.loc[["improved_astar", "weighted_astar", "rrt_star", "apf"], "length_ratio"].notna().all()
    assert (t2["fires_without_exact"] == 0).all()  # exact A* solved every fire
    c = subprocess.run([sys.executable, "-m", "uavfire.check", str(tmp_path)], capture_output=True, text=True)
    assert c.returncode == 0, c.stdout + c.stderr


def test_submitit_local_launcher_runs_the_same_jobs(tmp_path):
    p = bench("--multirun", "experiment=smoke", "planner=astar", "seed=0", "hydra/launcher=submitit_local",
              f"out={tmp_path}", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert len(ResultStore(tmp_path).runs()) == 1


def test_a_failing_job_does_not_stop_the_others(tmp_path):
    p = bench("--multirun", "experiment=smoke", "planner=astar", "seed=0", "days=1,-1", f"out={tmp_path}",
              cwd=tmp_path)
    assert p.returncode == 1
    assert "sweep: 1 job(s) failed" in p.stderr and "days=-1.0 is not allowed" in p.stderr
    assert len(ResultStore(tmp_path).runs()) == 1


def test_a_failing_job_of_a_joblib_sweep_exits_1_not_2(tmp_path):
    # the sweep's parent only runs the callback (the module uavfire.bench, not __main__):
    # a failed job after composition is exit 1, as with the basic launcher, not bad input
    p = bench("--multirun", "experiment=smoke", "planner=astar", "seed=0", "days=1,-1", "hydra/launcher=joblib",
              "hydra.launcher.n_jobs=2", f"out={tmp_path}", cwd=tmp_path)
    assert p.returncode == 1, p.stderr
    assert "sweep: 1 job(s) failed" in p.stderr and "days=-1.0 is not allowed" in p.stderr


def test_bad_base_config_stops_the_sweep_before_any_job(tmp_path):
    p = bench("--multirun", "experiment=smoke", "reps=0", f"out={tmp_path / 'res'}", cwd=tmp_path)
    assert p.returncode == 2 and "reps=0 is not allowed" in p.stderr
    assert not (tmp_path / "res").exists()


def test_representative_jobs_compose_every_group_combination_and_every_value():
    from uavfire.bench import representative_jobs

    groups = ("city", "planner")
    batch = [[f"seed={s}", f"city={c}", f"planner={p}"] for s in range(20) for c in ("small", "dual", "large")
             for p in ("astar", "improved_astar", "weighted_astar", "rrt_star", "apf")]
    kept = representative_jobs(batch, lambda k: k in groups)
    assert len(kept) == 15 + 19  # the paper sweep: 15 (city, planner) pairs, then one job for each further seed
    assert {tuple(j[1:]) for j in kept} == {tuple(j[1:]) for j in batch}
    assert {j[0] for j in kept} == {j[0] for j in batch}
    assert all(j in batch for j in kept)
    # a value under a swept group's package changes schema with the option: its whole product is composed
    batch = [[f"planner={p}", f"planner.w={w}", "seed=1"] for p in ("a", "b") for w in (1, 2, 3)]
    assert representative_jobs(batch, lambda k: k == "planner") == batch


def test_bad_override_in_a_late_job_stops_the_sweep_before_any_job(tmp_path):
    # seed=abc is only in the last jobs: only representatives are composed up front, and they include it
    p = bench("--multirun", "experiment=smoke", "planner=astar,weighted_astar", "seed=0,1,abc", f"out={tmp_path / 'res'}",
              cwd=tmp_path)
    assert p.returncode == 2 and "Value 'abc'" in p.stderr, p.stderr
    assert not (tmp_path / "res").exists()  # nothing left behind: no run, no sweep directory
    # into an existing directory: it stays, with nothing new in it
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "keep.txt").write_text("x")
    p = bench("--multirun", "experiment=smoke", "planner=astar", "seed=0,abc", f"out={tmp_path / 'old'}", cwd=tmp_path)
    assert p.returncode == 2
    assert sorted(f.name for f in (tmp_path / "old").iterdir()) == ["keep.txt"]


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
    visible = {str(f.relative_to(out)) for t in RUN_TABLES for f in (out / t).rglob("*.parquet")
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


def _paper_loader_and_master(extra=()):
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    from uavfire.config import CONF_MODULE, register

    register()
    ctx = initialize_config_module(config_module=CONF_MODULE, version_base="1.3")
    ctx.__enter__()
    loader = GlobalHydra.instance().config_loader()
    master = loader.load_configuration("config", ["experiment=paper", "hydra/launcher=joblib", *extra],
                                       RunMode.MULTIRUN)
    return ctx, loader, master


def test_job_composer_gives_hydras_composition_of_every_job():
    import pytest
    from hydra.errors import ConfigCompositionException
    from omegaconf import OmegaConf

    from uavfire import jobs

    jobs._templates.clear()
    ctx, loader, master = _paper_loader_and_master(["hydra.launcher.n_jobs=2"])
    try:
        composer = jobs.JobComposer(loader)
        batch = [[f"seed={s}", f"city={c}", f"planner={p}", f"days={d}", f"out=/tmp/o{s}"]
                 for c in ("small", "large") for p in ("astar", "rrt_star") for s in range(3) for d in (1, 2.5)]
        # a string is a plain value (the second apf job is derived); a list and an added key are not
        batch += [["seed=4", "city=small", "planner=apf", "city.base=origin"],
                  ["seed=5", "city=small", "planner=apf", "city.base=centre"],
                  ["seed=6", "city=small", "planner=astar", "city.no_fly=[]"],
                  ["seed=7", "city=small", "planner=astar", "+fleet.note=7"]]
        for job in batch:
            ours, hydras = composer.compose(master, job), loader.load_sweep_config(master, job)
            assert OmegaConf.to_yaml(ours) == OmegaConf.to_yaml(hydras), job
            assert OmegaConf.to_container(ours) == OmegaConf.to_container(hydras), job
            assert OmegaConf.is_struct(ours) and not OmegaConf.is_readonly(ours.hydra)
            assert ours.seed == int(job[0].split("=")[1])
        # one template per signature: the four (city, planner) pairs, apf with city.base, the list, the added key
        assert len(jobs._templates) == 4 + 3
        # a value Hydra refuses is refused the same way, also when a template exists
        for job in (["seed=abc", "city=small", "planner=astar", "days=1", "out=/tmp/o"],
                    ["seed=1", "city=small", "planner=astar", "days=1", "ou=/tmp/o"]):
            with pytest.raises(ConfigCompositionException) as ours:
                composer.compose(master, job)
            with pytest.raises(ConfigCompositionException) as hydras:
                loader.load_sweep_config(master, job)
            assert str(ours.value) == str(hydras.value)
    finally:
        ctx.__exit__(None, None, None)
        jobs._templates.clear()


def test_joblib_sweep_runs_each_job_with_its_own_values(tmp_path):
    # one worker: the second and third jobs are derived from the first one's template
    p = bench("--multirun", "experiment=smoke", "planner=astar", "seed=0,1,2", "days=0.5", "hydra/launcher=joblib",
              "hydra.launcher.n_jobs=1", f"out={tmp_path / 'res'}", f"hydra.sweep.dir={tmp_path / 'sweep'}",
              cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    store = ResultStore(tmp_path / "res")
    assert sorted(r["config"]["seed"] for r in store.runs()) == [0, 1, 2]
    assert all(r["config"]["days"] == 0.5 for r in store.runs())
