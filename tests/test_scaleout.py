"""Scale-out on existing engines: the Ray launcher gives joblib's rows; the Slurm and Ray-cluster
launcher configs compose into what their engines need."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import pytest
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

from uavfire.config import CONF_MODULE, register
from uavfire.results import ResultStore

HAS_RAY = importlib.util.find_spec("ray") is not None and importlib.util.find_spec("hydra_plugins.hydra_ray_launcher")
SMOKE = ["--multirun", "experiment=smoke", "planner=astar", "seed=0,1"]


def bench(*args, cwd, env=None):
    return subprocess.run([sys.executable, "-m", "uavfire.bench", *args], capture_output=True, text=True, cwd=cwd,
                          env=env)


def rows(out, table):
    df = ResultStore(out).load(table)
    df = df.drop(columns=[c for c in df.columns if c.endswith("runtime_s")])
    keys = [c for c in ("run_id", "fire_id", "uav", "smoothed", "t_s") if c in df.columns]
    return df.sort_values(keys, kind="stable").reset_index(drop=True)


def hydra_cfg(*overrides):
    register()
    with initialize_config_module(config_module=CONF_MODULE, version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides), return_hydra_config=True)


@pytest.mark.skipif(not HAS_RAY, reason="the ray extra is not installed (make install-ray)")
def test_a_two_job_ray_run_gives_joblibs_rows(tmp_path):
    ray_out, joblib_out = tmp_path / "ray", tmp_path / "joblib"
    env = {**os.environ, "RAY_ENABLE_UV_RUN_RUNTIME_ENV": "0"}
    p = bench(*SMOKE, "hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2",
              "+hydra.launcher.ray.init.include_dashboard=false", f"out={ray_out}", cwd=tmp_path, env=env)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "Ray Launcher is launching 2 jobs" in p.stdout + p.stderr
    q = bench(*SMOKE, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", f"out={joblib_out}", cwd=tmp_path)
    assert q.returncode == 0, q.stderr[-3000:]
    assert len(ResultStore(ray_out).runs()) == 2
    for table in ("missions", "legs", "trajectories", "cities"):
        a, b = rows(ray_out, table), rows(joblib_out, table)
        assert len(a) > 0 and a.equals(b), table


def test_slurm_launcher_config_holds_the_cluster_settings(tmp_path):
    cfg = hydra_cfg("hydra/launcher=slurm", "hydra.launcher.partition=cpu", "out=/shared/res")
    lc = cfg.hydra.launcher
    assert lc._target_.endswith("submitit_launcher.SlurmLauncher")
    assert (lc.partition, lc.timeout_min, lc.cpus_per_task, lc.mem_gb, lc.array_parallelism) == ("cpu", 240, 1, 16, 64)
    # the sbatch script exports the shared numba cache, as submitit writes it
    os.environ["NUMBA_CACHE_DIR"] = os.environ.get("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    from hydra.core.hydra_config import HydraConfig

    HydraConfig.instance().set_config(cfg)
    setup = list(OmegaConf.to_container(lc, resolve=True)["setup"])
    assert f"export NUMBA_CACHE_DIR={os.environ['NUMBA_CACHE_DIR']}" in setup
    from submitit.slurm.slurm import _make_sbatch_string  # what submitit's SlurmExecutor writes (no srun here)

    text = _make_sbatch_string(command="python -m uavfire.bench", folder=tmp_path / "sub", partition=lc.partition,
                               time=lc.timeout_min, cpus_per_task=lc.cpus_per_task, mem=f"{lc.mem_gb}GB", setup=setup)
    for line in ("#SBATCH --partition=cpu", "#SBATCH --time=240", "#SBATCH --cpus-per-task=1", "#SBATCH --mem=16GB",
                 f"export NUMBA_CACHE_DIR={os.environ['NUMBA_CACHE_DIR']}"):
        assert line in text, line


@pytest.mark.skipif(not HAS_RAY, reason="the ray extra is not installed (make install-ray)")
def test_ray_cluster_launcher_connects_to_a_running_cluster():
    cfg = hydra_cfg("hydra/launcher=ray_cluster")
    lc = cfg.hydra.launcher
    assert lc._target_.endswith("ray_launcher.RayLauncher")
    assert lc.ray.init.address == "auto" and lc.ray.remote.num_cpus == 1
    assert "NUMBA_CACHE_DIR" in lc.ray.init.runtime_env.env_vars
