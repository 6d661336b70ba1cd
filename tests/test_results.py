"""The Parquet results store: layout, provenance, atomic writes, resumability."""

from __future__ import annotations

import json

import pandas as pd
import pyarrow.parquet as pq
import pytest

import uavfire.results as results
from uavfire import schema
from uavfire.results import ResultsError, ResultStore, config_hash


def tables(n=3, seed=0):
    m = pd.DataFrame({"run_id": ["r"] * n, "seed": [seed] * n, "fire_id": range(n), "length_m": [1.0, 2.0, 3.0][:n]})
    legs = m.assign(uav=0)
    traj = pd.DataFrame({"run_id": ["r"] * 2, "fire_id": [0, 0], "t_s": [0.0, 1.0]})
    trace = pd.DataFrame({"run_id": ["r"] * 2, "fire_id": [0, 0], "iteration": [5, 9], "elapsed_s": [0.01, 0.02],
                          "cost_m": [12.0, 10.5]})
    return {"missions": schema.frame("missions", m, fill=True), "legs": schema.frame("legs", legs, fill=True),
            "trajectories": schema.frame("trajectories", traj, fill=True),
            "leg_traces": schema.frame("leg_traces", trace, fill=True)}


def test_write_and_load_a_run(tmp_path):
    store = ResultStore(tmp_path)
    cfg = {"seed": 0, "planner": {"name": "astar"}, "out": str(tmp_path)}
    rid = config_hash(cfg)
    assert not store.has_run(rid)
    store.write_run(rid, cfg, "dual", "astar", tables())
    assert store.has_run(rid)
    f = tmp_path / "missions" / "city=dual" / "planner=astar" / f"run-{rid}.parquet"
    assert f.is_file()
    meta = pq.read_schema(f).metadata
    assert json.loads(meta[b"uavfire.config"])["planner"] == {"name": "astar"}
    assert meta[b"uavfire.version"] == b"0.1.0"
    assert b"numba" in meta[b"uavfire.libraries"] and meta[b"uavfire.git_revision"]
    df = store.load("missions")
    assert list(df["city"].unique()) == ["dual"] and list(df["planner"].unique()) == ["astar"]
    assert sorted(df["length_m"]) == [1.0, 2.0, 3.0]
    # the partition columns live in the path only: a plain reader of the dataset sees them once
    plain = pd.read_parquet(tmp_path / "missions")
    assert list(plain.columns).count("city") == 1 and len(plain) == 3


def test_load_reads_only_the_runs_given(tmp_path):
    store = ResultStore(tmp_path)
    for seed, city in ((0, "dual"), (1, "dual"), (0, "small")):
        cfg = {"seed": seed, "city": city, "planner": {"name": "astar"}, "out": str(tmp_path)}
        store.write_run(config_hash(cfg), cfg, city, "astar", tables(n=seed + 2, seed=seed))
    runs = store.runs()
    mine = [r for r in runs if r["city"] == "dual" and r["config"]["seed"] == 1]
    one = store.load("missions", runs=mine)
    assert len(one) == 3 and set(one["seed"]) == {1} and set(one["city"]) == {"dual"}
    full = store.load("missions")
    assert len(full) == 2 + 3 + 2
    pd.testing.assert_frame_equal(full[(full["seed"] == 1) & (full["city"] == "dual")].reset_index(drop=True),
                                  one.reset_index(drop=True))


def test_a_run_without_manifest_is_incomplete_and_ignored(tmp_path):
    store = ResultStore(tmp_path)
    store.write_run("a" * 16, {"seed": 0}, "small", "astar", tables())
    store.write_run("b" * 16, {"seed": 1}, "small", "astar", tables(seed=1))
    (tmp_path / "_runs" / ("b" * 16 + ".json")).unlink()  # as if killed before the manifest
    assert not store.has_run("b" * 16)
    assert set(store.load("missions")["seed"]) == {0}
    store.write_run("b" * 16, {"seed": 1}, "small", "astar", tables(seed=1))  # the resume overwrites
    df = store.load("missions")
    assert len(df) == 6 and set(df["seed"]) == {0, 1}


def test_a_crash_while_writing_leaves_no_file(tmp_path, monkeypatch):
    store = ResultStore(tmp_path)

    def broken(table, where, **kw):
        with open(where, "wb") as f:
            f.write(b"PAR1 half a file")
        raise OSError("disk full")

    monkeypatch.setattr(results.pq, "write_table", broken)
    with pytest.raises(OSError, match="disk full"):
        store.write_run("c" * 16, {"seed": 0}, "small", "astar", tables())
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []
    assert not store.has_run("c" * 16)


def test_config_hash_ignores_the_results_directory_only():
    a = {"seed": 0, "out": "x", "planner": {"name": "astar"}}
    assert config_hash(a) == config_hash({**a, "out": "y"})
    assert config_hash(a) != config_hash({**a, "seed": 1})
    assert config_hash(a) == config_hash(dict(reversed(list(a.items()))))


def test_a_store_without_runs_says_so(tmp_path):
    (tmp_path / "new" / "dir").mkdir(parents=True)
    with pytest.raises(ResultsError, match="no complete runs"):
        ResultStore(tmp_path / "new").load("missions")
    with pytest.raises(ValueError, match="unknown table"):
        ResultStore(tmp_path).load("nope")


def _damage(root, run_id, how):
    man = root / "_runs" / f"{run_id}.json"
    files = json.loads(man.read_text())["files"]
    if how == "empty manifest":
        man.write_text("")
        return str(man.relative_to(root)), "empty"
    if how == "truncated manifest":
        man.write_text(man.read_text()[:40])
        return str(man.relative_to(root)), "truncated"
    if how == "missing file":
        (root / files["legs"]).unlink()
        return files["legs"], "missing"
    if how == "truncated parquet":
        f = root / files["trajectories"]
        f.write_bytes(f.read_bytes()[:-30])
        return files["trajectories"], "truncated"
    if how == "corrupt parquet":  # same size, bytes flipped in the middle: only the checksum sees it
        f = root / files["missions"]
        b = bytearray(f.read_bytes())
        b[len(b) // 2] ^= 0xFF
        f.write_bytes(bytes(b))
        return files["missions"], "corrupt"
    if how in ("older model", "no model version"):  # intact files, measured by an older uavfire
        m = json.loads(man.read_text())
        if how == "older model":
            m["model_version"] = 1
        else:
            del m["model_version"]
        man.write_text(json.dumps(m))
        return str(man.relative_to(root)), "model version 1"
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["empty manifest", "truncated manifest", "missing file", "truncated parquet",
                                 "corrupt parquet", "older model", "no model version"])
def test_a_damaged_run_is_named_skipped_and_rerun(tmp_path, how):
    store = ResultStore(tmp_path)
    store.write_run("a" * 16, {"seed": 0}, "small", "astar", tables())
    store.write_run("b" * 16, {"seed": 1}, "small", "astar", tables(seed=1))
    path, word = _damage(tmp_path, "b" * 16, how)
    store = ResultStore(tmp_path)
    assert store.has_run("a" * 16) and not store.has_run("b" * 16)  # a sweep reruns b
    [d] = store.damaged()
    assert d.run_id == "b" * 16 and d.path == path and word in d.reason
    assert set(store.load("missions")["seed"]) == {0}  # readers skip it
    store.write_run("b" * 16, {"seed": 1}, "small", "astar", tables(seed=1))  # the rerun heals it
    assert store.damaged() == [] and set(store.load("missions")["seed"]) == {0, 1}


def test_a_damaged_city_file_is_rewritten(tmp_path):
    b = pd.DataFrame({"id": [1, 2], "x_m": [0.0, 50.0], "y_m": [0.0, 0.0], "width_m": [10.0, 10.0],
                      "depth_m": [10.0, 10.0], "height_m": [30.0, 90.0], "type": ["villa", "commercial"],
                      "cluster": [0, 1]})
    store = ResultStore(tmp_path)
    p = store.write_city("small", 3, "cid", b, {"seed": 3})
    assert store.city("small", 3)[["seed", "config_hash"]].drop_duplicates().values.tolist() == [[3, "cid"]]
    p.write_bytes(b"PAR1 garbage")
    assert [d.path for d in store.city_damage()] == [str(p.relative_to(tmp_path))] and store.city("small", 3) is None
    store.write_city("small", 3, "cid", b, {"seed": 3})
    assert store.city_damage() == [] and len(store.city("small", 3)) == 2


def test_bench_heals_a_damaged_directory(tmp_path, movingai_dir):
    import subprocess
    import sys

    args = [sys.executable, "-m", "uavfire.bench", f"map={movingai_dir / 'arena.map'}", "fleet.size=1", "reps=2",
            "missions=3", f"out={tmp_path}"]
    assert subprocess.run(args, capture_output=True, text=True, cwd=tmp_path).returncode == 0
    store = ResultStore(tmp_path)
    victim = store.runs()[1]["run_id"]
    _damage(tmp_path, victim, "truncated manifest")
    c = subprocess.run([sys.executable, "-m", "uavfire.check", str(tmp_path)], capture_output=True, text=True)
    assert c.returncode == 1 and f"damaged: run {victim}: _runs/{victim}.json" in c.stdout
    p = subprocess.run(args, capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0 and "1 run(s) written, 1 already present" in p.stdout, p.stdout + p.stderr
    store = ResultStore(tmp_path)
    assert store.damaged() == [] and len(store.runs()) == 2
    c = subprocess.run([sys.executable, "-m", "uavfire.check", str(tmp_path)], capture_output=True, text=True)
    assert "damaged" not in c.stdout  # (map queries fly alone, so their overlaps are not checked here)
