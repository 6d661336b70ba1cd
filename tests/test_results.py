"""The Parquet results store: layout, provenance, atomic writes, resumability."""

from __future__ import annotations

import json

import pandas as pd
import pyarrow.parquet as pq
import pytest

import uavfire.results as results
from uavfire import schema
from uavfire.results import ResultsError, ResultStore, check_out_dir, config_hash


def tables(n=3, seed=0):
    m = pd.DataFrame({"run_id": ["r"] * n, "seed": [seed] * n, "fire_id": range(n), "length_m": [1.0, 2.0, 3.0][:n]})
    legs = m.assign(uav=0)
    traj = pd.DataFrame({"run_id": ["r"] * 2, "fire_id": [0, 0], "t_s": [0.0, 1.0]})
    return {"missions": schema.frame("missions", m, fill=True), "legs": schema.frame("legs", legs, fill=True),
            "trajectories": schema.frame("trajectories", traj, fill=True)}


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


def test_out_dir_checks(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ResultsError, match="is a file"):
        check_out_dir(f)
    assert check_out_dir(tmp_path / "new" / "dir").is_dir()
    with pytest.raises(ResultsError, match="no complete runs"):
        ResultStore(tmp_path / "new").load("missions")
    with pytest.raises(ValueError, match="unknown table"):
        ResultStore(tmp_path).load("nope")
