"""The results store with many writers: unique temporaries, a city written once, atomic failure records,
sweep folders that cannot collide."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import socket
import subprocess
import sys

import pandas as pd
import pyarrow.parquet as pq
import pytest

from uavfire import atomic
from uavfire.results import ResultStore

BUILDING = dict(id=0, x_m=32.5, y_m=40.0, width_m=15.0, depth_m=10.0, height_m=12.0, type="commercial", cluster=0)


def hidden(d):
    return sorted(p.name for p in d.rglob(".*"))


def test_temporary_names_hold_host_pid_and_a_random_part(tmp_path):
    a, b = atomic.temp_path(tmp_path / "x.parquet"), atomic.temp_path(tmp_path / "x.parquet")
    assert a != b and a.parent == tmp_path and a.name.startswith(".x.parquet.") and a.name.endswith(".tmp")
    host = socket.gethostname().split(".")[0]
    assert a.name.startswith(f".x.parquet.{atomic._host()}-{os.getpid()}-") and atomic._host()[:3] == host[:3]


def test_create_once_keeps_the_first_writers_file(tmp_path):
    target = tmp_path / "d" / "f.bin"
    assert atomic.create_once(target, lambda p: p.write_bytes(b"first")) is True

    def late(p):  # another writer publishes while this one is still writing
        p.write_bytes(b"second")
    assert atomic.create_once(target, late) is False
    assert target.read_bytes() == b"first" and hidden(tmp_path) == []

    def racing(p):
        p.write_bytes(b"mine")
        (tmp_path / "d" / "g.bin").write_bytes(b"theirs")  # got there between our start and our publish
    assert atomic.create_once(tmp_path / "d" / "g.bin", racing) is False
    assert (tmp_path / "d" / "g.bin").read_bytes() == b"theirs" and hidden(tmp_path) == []


def test_create_once_without_hard_links_renames(tmp_path, monkeypatch):
    def no_link(src, dst):
        raise OSError(1, "Operation not permitted")  # EPERM: a file system without hard links
    monkeypatch.setattr(atomic.os, "link", no_link)
    assert atomic.create_once(tmp_path / "f", lambda p: p.write_text("x")) is True
    assert (tmp_path / "f").read_text() == "x" and hidden(tmp_path) == []


def test_a_city_another_job_wrote_first_counts_as_written(tmp_path, monkeypatch):
    store = ResultStore(tmp_path)
    path = store.city_path("tiny", 0, "abc")
    real = pq.write_table
    other = {}

    def write_table(table, where, **kw):  # the other job's copy lands while ours is being written
        real(table, where, **kw)
        if not path.exists():
            real(table.replace_schema_metadata({b"writer": b"other"}), path)
            other["bytes"] = path.read_bytes()
    monkeypatch.setattr(pq, "write_table", write_table)
    assert store.write_city("tiny", 0, "abc", pd.DataFrame([BUILDING]), {"x": 1}) == path
    assert path.read_bytes() == other["bytes"] and hidden(tmp_path) == []
    assert store.city("tiny", 0)["seed"].tolist() == [0]


def _write_city(root, barrier, q):
    barrier.wait()
    try:
        p = ResultStore(root).write_city("tiny", 0, "abc", pd.DataFrame([BUILDING]), {"x": 1})
        q.put(str(p))
    except Exception as exc:  # noqa: BLE001
        q.put(f"error {exc!r}")


def test_concurrent_jobs_write_one_city_file(tmp_path):
    ctx = mp.get_context("spawn")
    n = 4
    barrier, q = ctx.Barrier(n), ctx.Queue()
    procs = [ctx.Process(target=_write_city, args=(str(tmp_path), barrier, q)) for _ in range(n)]
    for p in procs:
        p.start()
    got = [q.get(timeout=120) for _ in range(n)]
    for p in procs:
        p.join(60)
    path = ResultStore(tmp_path).city_path("tiny", 0, "abc")
    assert got == [str(path)] * n
    assert [p.name for p in path.parent.iterdir()] == [path.name] and hidden(tmp_path) == []
    assert ResultStore(tmp_path).city_damage() == []


def test_failure_records_are_written_whole(tmp_path, monkeypatch):
    from uavfire import bench

    p = bench.record_failure(tmp_path, 3, ["days=-1"], ValueError("days=-1 is not allowed"))
    assert json.loads(p.read_text()) == {"job": 3, "overrides": ["days=-1"], "error": "ValueError: days=-1 is not allowed"}

    def broken(self, text):  # the disk fills up half way through
        self.write_bytes(text[:5].encode())
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(atomic.Path, "write_text", broken)
    with pytest.raises(OSError):
        bench.record_failure(tmp_path, 4, [], ValueError("x"))
    assert sorted(q.name for q in (tmp_path / "_failures").iterdir()) == ["3.json"]


def test_sweep_folders_of_the_same_second_differ():
    from hydra import compose, initialize_config_module
    from uavfire.config import CONF_MODULE, register

    register()
    dirs = []
    for _ in range(2):
        with initialize_config_module(config_module=CONF_MODULE, version_base="1.3"):
            cfg = compose(config_name="config", overrides=["out=R"], return_hydra_config=True)
            from hydra.core.hydra_config import HydraConfig

            HydraConfig.instance().set_config(cfg)
            dirs.append(str(cfg.hydra.sweep.dir))
    assert dirs[0] != dirs[1]
    assert all(d.startswith("R/_hydra/multirun/") for d in dirs)
    # the unique part names this host and process
    assert f"-{os.getpid()}-" in dirs[0]


def test_two_sweeps_started_together_keep_their_own_folders(tmp_path, movingai_dir):
    args = [sys.executable, "-m", "uavfire.bench", "--multirun", f"map={movingai_dir / 'Simple.3dmap'}",
            "fleet.size=1", "missions=2", "reps=1", "days=-1,-2", f"out={tmp_path}"]
    procs = [subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    for p in procs:
        p.communicate(timeout=300)
        assert p.returncode == 1
    sweeps = sorted((tmp_path / "_hydra" / "multirun").iterdir())
    assert len(sweeps) == 2
    for s in sweeps:
        assert sorted(f.name for f in (s / "_failures").iterdir()) == ["0.json", "1.json"]
