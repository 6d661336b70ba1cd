"""The Hydra entry point end to end (map mode), config checks and resumability."""

from __future__ import annotations

import subprocess
import sys

import pytest
from omegaconf import OmegaConf

from uavfire.config import compose, resolve
from uavfire.errors import ConfigError
from uavfire.results import ResultStore


def bench(*args, cwd):
    return subprocess.run([sys.executable, "-m", "uavfire.bench", *args], capture_output=True, text=True, cwd=cwd)


def files(path):
    return sorted(p for p in path.rglob("*") if p.is_file()) if path.exists() else []


def test_map_experiment_writes_rows_and_resumes(tmp_path, movingai_dir):
    out = tmp_path / "res"
    # one UAV per scenario: the MovingAI optimal lengths are for single queries
    args = [f"map={movingai_dir / 'Simple.3dmap'}", "fleet.size=1", f"out={out}", "reps=2", "missions=15"]
    p = bench(*args, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "2 run(s) written" in p.stdout
    store = ResultStore(out)
    m = store.load("missions")
    assert len(m) == 30 and set(m["seed"]) == {0, 1}
    assert (m["status"] == "ok").all() and set(m["city"]) == {"map-Simple"} and set(m["planner"]) == {"astar"}
    # exact A* reproduces the scenario file's optimal lengths
    assert (abs(m["length_m"] - m["optimal_m"]) <= 1e-3).all()
    legs, traj = store.load("legs"), store.load("trajectories")
    assert len(legs) == 30 and traj.groupby(["seed", "fire_id"]).ngroups == 30
    assert set(traj["smoothed"]) == {False, True}
    before = files(out)
    p = bench(*args[:-2], "reps=3", "missions=15", cwd=tmp_path)  # seeds 0, 1 present: only seed 2 runs
    assert p.returncode == 0 and "1 run(s) written, 2 already present" in p.stdout
    assert set(before) < set(files(out))
    assert len(store.load("missions")) == 45


@pytest.mark.parametrize(
    "override, needle",
    [("reps=0", "reps=0 is not allowed"), ("days=-1", "days=-1.0 is not allowed"),
     ("planner=nope", "Could not find 'planner/nope'"), ("seed=abc", "Value 'abc'"),
     ("city=nope", "Could not find 'city/nope'"), ("experiment=nope", "Could not find 'experiment/nope'"),
     ("fleet.size=0", "fleet.size=0 is not allowed"), ("planner=improved_astar planner.a=-1", "planner.a=-1"),
     ("foo=1", "Key 'foo' not in 'Config'"), ("map=/nonexistent.3dmap", "is not a file"),
     ("uav.cruise_mps=0", "uav.cruise_mps=0.0 is not allowed"),
     ("planner.max_expansions=0", "planner.max_expansions=0 is not allowed")],
)
def test_bad_input_exits_nonzero_and_writes_nothing(tmp_path, override, needle):
    out = tmp_path / "res"
    p = bench(*override.split(), f"out={out}", cwd=tmp_path)
    assert p.returncode != 0
    assert needle in p.stderr + p.stdout
    assert files(tmp_path) == []


def test_out_that_is_a_file_is_refused(tmp_path, movingai_dir):
    f = tmp_path / "res"
    f.write_text("not a directory")
    p = bench(f"map={movingai_dir / 'arena.map'}", f"out={f}", cwd=tmp_path)
    assert p.returncode == 2 and "is a file" in p.stderr


def test_compose_and_resolve_in_process():
    cfg = compose(["planner=astar", "seed=3", "reps=2"])
    c = resolve(cfg)
    assert c.seed == 3 and c.planner.name == "astar" and c.uav.cruise_mps == 23.0
    with pytest.raises(ConfigError, match="reps=0"):
        resolve(compose(["reps=0"]))
    assert OmegaConf.select(cfg, "uav.ascent_mps") == 6.0


def test_mode_probe_is_skipped_only_where_no_config_can_set_the_mode():
    """``python -m uavfire.bench`` answers Hydra's ``hydra.mode`` probe without composing (0.3-0.5 s
    of the cold start) unless an override or option could bring a config that sets the mode."""
    from uavfire.bench import mode_needs_config

    plain = ["planner=improved_astar", "city=dual", "reps=1", "days=1", "out=/tmp/x", "planner.a=2"]
    assert not mode_needs_config(plain, plain) and not mode_needs_config(["fleet.size=3"], ["--multirun", "fleet.size=3"])
    for o in ("hydra.mode=MULTIRUN", "+hydra.job.chdir=true", "++hydra.mode=RUN", "hydra/launcher=joblib",
              "experiment=paper", "hydra.searchpath=[file:///x]", "~hydra.callbacks"):
        assert mode_needs_config([*plain, o], [*plain, o]), o
    for opt in (["--config-dir", "/x"], ["-cd=/x"], ["--config-name", "other"], ["-cp", "/x"]):
        assert mode_needs_config(plain, [*opt, *plain]), opt


def test_packaged_config_leaves_hydra_mode_unset():
    """What the skipped probe relies on: uavfire's own config sets no ``hydra.mode``."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module

    from uavfire.config import CONF_MODULE, register

    register()
    with initialize_config_module(config_module=CONF_MODULE, version_base="1.3"):
        for city in ("small", "dual"):
            for planner in ("astar", "improved_astar", "jps"):
                cfg = hydra_compose(config_name="config", overrides=[f"city={city}", f"planner={planner}"],
                                    return_hydra_config=True)
                assert cfg.hydra.mode is None
