"""The gauges' disk store: a warm process loads the very array qhull gave, never a stale one,
and a run with a warm store and a warm numba cache never imports scipy's heavy subpackages."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from uavfire.motion import move_set
from uavfire.planners import gauge_store, lattice


@pytest.fixture()
def store(tmp_path, monkeypatch):
    d = tmp_path / "gauges"
    monkeypatch.setenv(gauge_store.ENV, str(d))
    monkeypatch.setattr(lattice, "_GAUGES", {})  # nothing kept in this process
    return d


def _no_qhull(monkeypatch):
    import scipy.spatial

    def refuse(*a, **k):
        raise AssertionError("qhull was asked for a stored gauge")

    monkeypatch.setattr(scipy.spatial, "ConvexHull", refuse)


def test_a_stored_gauge_is_the_computed_one_bit_for_bit(store, monkeypatch):
    ms = move_set("pitch_limited", 30.0, 2)
    costs = ms.cells * 5.0 + 0.25 * np.arange(len(ms.cells))
    want = lattice.gauge(ms, costs, True)
    got = lattice.cached_gauge(ms, costs, True)
    assert got.tobytes() == want.tobytes() and got.shape == want.shape
    assert len(list(store.glob("*.npy"))) == 1 and not list(store.glob(".*"))  # no temporary left
    # a fresh process (the kept copies dropped) loads it without qhull
    monkeypatch.setattr(lattice, "_GAUGES", {})
    _no_qhull(monkeypatch)
    again = lattice.cached_gauge(ms, costs, True)
    assert again.tobytes() == want.tobytes() and again.flags.c_contiguous


def test_every_input_and_the_function_key_its_own_file(store):
    ms = move_set("pitch_limited", 30.0, 2)
    keys = {gauge_store.digest(lattice.gauge, ms.moves, ms.cells, True),
            gauge_store.digest(lattice.gauge, ms.moves, ms.cells, False),
            gauge_store.digest(lattice.gauge, ms.moves, ms.cells * (1 + 1e-15), True),
            gauge_store.digest(lattice.gauge, move_set("pitch_limited", 45.0, 2).moves, ms.cells, True)}
    assert len(keys) == 4

    def other(ms, costs, fold_z=False):  # another function: another file, never the old one
        return np.zeros((1, 3))

    assert gauge_store.digest(other, ms.moves, ms.cells, True) not in keys
    # another scipy (another qhull) keys another file: read from its version file, scipy not imported
    assert b"version" in gauge_store._scipy_version_text()
    gauge_store._scipy_version_text.cache_clear()
    try:
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(gauge_store, "_scipy_version_text", lambda: b'version = "0.0"')
            assert gauge_store.digest(lattice.gauge, ms.moves, ms.cells, True) not in keys
    finally:
        gauge_store._scipy_version_text.cache_clear()
    with pytest.MonkeyPatch.context() as mp:  # and so does another numpy
        mp.setattr(gauge_store.np, "__version__", "0.0")
        assert gauge_store.digest(lattice.gauge, ms.moves, ms.cells, True) not in keys

    def nested(ms, costs, fold_z=False):  # a function with a nested code object keys the same file in every process
        return np.array([[c for c in (0.0, 0.0, 0.0)]])

    code = f"""
import numpy as np
from uavfire.planners import gauge_store
def nested(ms, costs, fold_z=False):
    return np.array([[c for c in (0.0, 0.0, 0.0)]])
print(gauge_store.digest(nested, np.zeros((2, 3), np.int64), np.ones(2), True))
"""
    other_process = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert other_process == gauge_store.digest(nested, np.zeros((2, 3), np.int64), np.ones(2), True)


@pytest.mark.parametrize("damage", [b"", b"not a numpy file", "wrong shape", "not finite"])
def test_a_damaged_file_is_recomputed_and_replaced(store, damage):
    ms = move_set("pitch_limited", 30.0, 2)
    key = gauge_store.digest(lattice.gauge, ms.moves, ms.cells, True)
    store.mkdir(parents=True)
    path = store / f"{key}.npy"
    if isinstance(damage, bytes):
        path.write_bytes(damage)
    else:
        np.save(path, np.ones((4, 2)) if damage == "wrong shape" else np.full((4, 3), np.nan))
    want = lattice.gauge(ms, ms.cells, True)
    assert lattice.cached_gauge(ms, ms.cells, True).tobytes() == want.tobytes()
    assert np.load(path).tobytes() == want.tobytes()


def test_no_store_or_an_unwritable_one_only_costs_the_computation(tmp_path, monkeypatch):
    ms = move_set("pitch_limited", 30.0, 2)
    want = lattice.gauge(ms, ms.cells, False)
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    for env in ("off", str(blocker / "gauges")):  # the store's directory cannot be made under a file
        monkeypatch.setenv(gauge_store.ENV, env)
        monkeypatch.setattr(lattice, "_GAUGES", {})
        assert lattice.cached_gauge(ms, ms.cells, False).tobytes() == want.tobytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_the_store_follows_the_numba_cache(tmp_path, monkeypatch):
    monkeypatch.delenv(gauge_store.ENV, raising=False)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    assert gauge_store.store_dir() == Path(gauge_store.__file__).resolve().parent / "__pycache__" / "gauges"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nb"))
    assert gauge_store.store_dir() == tmp_path / "nb" / "uavfire-gauges"
    monkeypatch.setenv(gauge_store.ENV, str(tmp_path / "own"))
    assert gauge_store.store_dir() == tmp_path / "own"
    monkeypatch.setenv(gauge_store.ENV, "off")
    assert gauge_store.store_dir() is None


#: scipy's subpackages that a run's path to its first plan once imported (about 0.45 s: the
#: city's height quantiles, the fire risk's window mean, the base's clearance, the heuristic's
#: qhull) and that a warm run now never imports; nor numba's lowering registries, which
#: ``uavfire._numba`` no longer loads for a cached kernel (with them scipy.linalg, for BLAS)
HEAVY_SCIPY = ("scipy.special", "scipy.ndimage", "scipy.spatial", "scipy.sparse", "scipy.linalg",
               "numba.np.arraymath")


def test_a_warm_run_imports_no_heavy_scipy_subpackage(tmp_path):
    env = {**os.environ, gauge_store.ENV: str(tmp_path / "gauges")}
    cmd = [sys.executable, "-X", "importtime", "-m", "uavfire.bench", "planner=improved_astar", "city=small",
           "reps=1", "days=1"]
    for i, cold in enumerate((True, False)):
        p = subprocess.run(cmd + [f"out={tmp_path / f'run{i}'}"], env=env, cwd=tmp_path, capture_output=True,
                           text=True, timeout=600)
        assert p.returncode == 0, p.stderr[-3000:]
        imported = {line.rsplit("|", 1)[-1].strip() for line in p.stderr.splitlines() if line.startswith("import time:")}
        heavy = sorted(m for m in imported if m.startswith(HEAVY_SCIPY))
        if cold:  # the first run computed the gauges with qhull and stored them
            assert "scipy.spatial" in imported and list((tmp_path / "gauges").glob("*.npy"))
        else:
            assert not heavy, f"a warm run imported {heavy[:8]}"
            assert list((tmp_path / "run1" / "_runs").glob("*.json"))  # and it did run
