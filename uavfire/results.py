"""The results store: a Parquet dataset of runs, atomic and resumable.

Layout under the results directory ``out/`` (docs/results.md documents every column)::

    out/missions/city=<city>/planner=<planner>/run-<run_id>.parquet
    out/legs/...          same partitioning
    out/trajectories/...  same partitioning
    out/cities/city=<city>/seed-<seed>-<city_id>.parquet     buildings table, once per (city, seed)
    out/_runs/<run_id>.json                                  manifest: a run is complete

A run is identified by the hash of its resolved config (the results directory
itself excluded). Each file is written to a hidden temporary name and renamed, so a
crash never leaves a half file; the manifest is written last, so a run without a
manifest is incomplete: :meth:`ResultStore.has_run` says no, a resumed sweep runs it
again and overwrites its (same-named) files, and :meth:`ResultStore.load` ignores
it. The partition columns ``city`` and ``planner`` live in the directory names
(hive style), which pyarrow, pandas, DuckDB and Polars read as columns.

Every file's schema metadata carries the resolved config, the package version, the
git revision and library versions (:func:`provenance`).
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

import uavfire
from uavfire.atomic import atomic_path, write_text

RUN_TABLES = ("missions", "legs", "trajectories")
PARTITIONS = ("city", "planner")


class ResultsError(ValueError):
    """A results directory that cannot be used; the message names the path."""


def config_hash(config: dict) -> str:
    """Stable 16-hex-digit hash of a config (keys sorted; the results directory excluded)."""
    c = {k: v for k, v in config.items() if k != "out"}
    blob = json.dumps(c, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def git_revision() -> str:
    """The checkout's git revision (with ``-dirty``), or ``unknown`` outside git."""
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5)
        if rev.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=5)
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(config: dict) -> dict[str, str]:
    """Schema metadata for every file of a run."""
    import numba
    import numpy
    import scipy

    libs = {"numpy": numpy.__version__, "numba": numba.__version__, "scipy": scipy.__version__,
            "pandas": pd.__version__, "pyarrow": pa.__version__}
    try:
        import hydra

        libs["hydra-core"] = hydra.__version__
    except ImportError:  # pragma: no cover
        pass
    return {
        "uavfire.config": json.dumps(config, sort_keys=True, default=str),
        "uavfire.version": uavfire.__version__,
        "uavfire.git_revision": git_revision(),
        "uavfire.libraries": json.dumps(libs, sort_keys=True),
    }


def _atomic_parquet(table: pa.Table, path: Path) -> None:
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def check_out_dir(out) -> Path:
    """The results directory, created if needed; raises :class:`ResultsError` if unusable."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ResultsError(f"out={str(out)!r} is a file; it must be a directory (created if missing)")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ResultsError(f"out={str(out)!r} cannot be created: {exc.strerror}") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise ResultsError(f"out={str(out)!r} is not writable")
    return p


class ResultStore:
    """One results directory."""

    def __init__(self, root):
        self.root = Path(root)

    # -- writing -------------------------------------------------------------
    def manifest_path(self, run_id: str) -> Path:
        return self.root / "_runs" / f"{run_id}.json"

    def has_run(self, run_id: str) -> bool:
        """Whether a complete run with this id exists (so a sweep may skip it)."""
        return self.manifest_path(run_id).is_file()

    def run_path(self, table: str, run_id: str, city: str, planner: str) -> Path:
        return self.root / table / f"city={city}" / f"planner={planner}" / f"run-{run_id}.parquet"

    def write_run(self, run_id: str, config: dict, city: str, planner: str, tables: dict[str, pd.DataFrame]) -> None:
        """Write one run's tables, then its manifest.

        ``tables`` maps each of :data:`RUN_TABLES` to a DataFrame without the
        partition columns (they are taken from ``city`` and ``planner``).
        """
        missing = set(RUN_TABLES) - set(tables)
        if missing:
            raise ValueError(f"write_run needs every table of {RUN_TABLES}; missing {sorted(missing)}")
        meta = provenance(config)
        files = {}
        for name in RUN_TABLES:
            df = tables[name].drop(columns=[c for c in PARTITIONS if c in tables[name].columns])
            t = pa.Table.from_pandas(df, preserve_index=False)
            t = t.replace_schema_metadata({**(t.schema.metadata or {}), **{k.encode(): v.encode() for k, v in meta.items()}})
            path = self.run_path(name, run_id, city, planner)
            _atomic_parquet(t, path)
            files[name] = str(path.relative_to(self.root))
        manifest = {"run_id": run_id, "city": city, "planner": planner, "files": files, "config": config,
                    **{k: meta[k] for k in ("uavfire.version", "uavfire.git_revision")}}
        write_text(json.dumps(manifest, indent=1, sort_keys=True, default=str), self.manifest_path(run_id))

    def write_city(self, city: str, seed: int, city_id: str, buildings: pd.DataFrame, config: dict) -> Path:
        """Write a city's buildings table once per (city, seed, city config)."""
        path = self.root / "cities" / f"city={city}" / f"seed-{seed}-{city_id}.parquet"
        if not path.exists():
            t = pa.Table.from_pandas(buildings.drop(columns=["city"], errors="ignore"), preserve_index=False)
            meta = {**provenance(config), "uavfire.seed": str(seed)}
            t = t.replace_schema_metadata({**(t.schema.metadata or {}), **{k.encode(): v.encode() for k, v in meta.items()}})
            _atomic_parquet(t, path)
        return path

    # -- reading -------------------------------------------------------------
    def runs(self) -> list[dict]:
        """Manifests of the complete runs."""
        d = self.root / "_runs"
        if not d.is_dir():
            return []
        return [json.loads(p.read_text()) for p in sorted(d.glob("*.json"))]

    def load(self, table: str) -> pd.DataFrame:
        """One table of every complete run, with ``city`` and ``planner`` as string columns."""
        if table not in RUN_TABLES:
            raise ValueError(f"unknown table {table!r}; allowed {RUN_TABLES}")
        runs = self.runs()
        if not runs:
            raise ResultsError(f"{self.root}: no complete runs found (no {self.root / '_runs'}/*.json)")
        files = [str(self.root / r["files"][table]) for r in runs]
        dataset = ds.dataset(files, format="parquet", partitioning="hive", partition_base_dir=str(self.root / table))
        df = dataset.to_table().to_pandas()
        for c in PARTITIONS:
            df[c] = df[c].astype(str)
        return df
