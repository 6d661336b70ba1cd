"""The results store: a Parquet dataset of runs, atomic and resumable.

Layout under the results directory ``out/`` (docs/results.md documents every column)::

    out/missions/city=<city>/planner=<planner>/run-<run_id>.parquet
    out/legs/...          same partitioning
    out/trajectories/...  same partitioning
    out/leg_traces/...    same partitioning (an anytime planner's cost trace per leg; empty files otherwise)
    out/cities/city=<city>/seed-<seed>-<city_id>.parquet     buildings table, once per (city, seed)
    out/_runs/<run_id>.json                                  manifest: a run is complete

A run is identified by the hash of its resolved config (the results directory
itself excluded). Each file is written to a hidden temporary name and renamed, so a
crash never leaves a half file; the manifest is written last, so a run without a
manifest is incomplete: :meth:`ResultStore.has_run` says no, a resumed sweep runs it
again and overwrites its (same-named) files, and :meth:`ResultStore.load` ignores
it. The manifest records each file's size and SHA-256, so a run whose manifest is
empty or truncated, or whose file is missing or corrupt, is *damaged*: it is named
by :meth:`ResultStore.damaged`, skipped by readers and rerun by the next sweep.
The columns of every table are :mod:`uavfire.schema`'s. The partition columns ``city`` and ``planner`` live in the directory names
(hive style), which pyarrow, pandas, DuckDB and Polars read as columns.

Every file's schema metadata carries the resolved config, the package version, the
git revision and library versions (:func:`provenance`).
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from uavfire import schema
from uavfire._version import __version__
from uavfire.atomic import atomic_path, create_once, write_text
from uavfire.errors import ResultsError  # noqa: F401 - re-exported: uavfire.results.ResultsError

RUN_TABLES = schema.RUN_TABLES

#: What a run's numbers mean for a given config. Raised when uavfire starts to measure the same
#: config differently, so that a sweep over an older results directory reruns those runs instead
#: of keeping their rows beside new ones (a run of another version is treated as damaged:
#: skipped by readers, rerun by the next ``bench``). 2: every trajectory timed by the speed
#: envelope of eq. 8-9 (25 December 2026; docs/model.md). 3: each voxel reserved and checked
#: only while a flight is near it, not for a whole segment (the same day; docs/fleet.md). A
#: manifest without the field is 1.
MODEL_VERSION = 3
PARTITIONS = schema.PARTITIONS["missions"]


def config_hash(config: dict) -> str:
    """Stable 16-hex-digit hash of a config (keys sorted; the results directory excluded)."""
    c = {k: v for k, v in config.items() if k != "out"}
    blob = json.dumps(c, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def experiment_hash(config: dict) -> str:
    """The ``config_hash`` column: the hash of a run's config without its seed.

    Every seed of one experiment (one planner config on one scenario source and
    setup) shares it, so the report groups rows by it; ``run_id`` also hashes the seed.
    """
    return config_hash({k: v for k, v in config.items() if k not in ("seed", "reps")})


def file_digest(path: Path) -> dict:
    """Size and SHA-256 of a file, as a manifest records them."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return {"bytes": path.stat().st_size, "sha256": h.hexdigest()}


@dataclass(frozen=True)
class Damage:
    """A run (or city file) that cannot be read: which run, which file, and why."""

    run_id: str
    path: str
    reason: str

    def __str__(self) -> str:
        return f"run {self.run_id}: {self.path}: {self.reason}"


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
        "uavfire.version": __version__,
        "uavfire.git_revision": git_revision(),
        "uavfire.libraries": json.dumps(libs, sort_keys=True),
    }


def _atomic_parquet(table: pa.Table, path: Path) -> None:
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


class ResultStore:
    """One results directory: every writer and every reader of it goes through here.

    A run is *intact* when its manifest parses, names a file for every table of
    :data:`RUN_TABLES`, and each file exists with the size and SHA-256 the manifest
    recorded and a Parquet footer with the schema's columns. A run that is not
    intact is *damaged* (:meth:`damaged` says which file and why): readers skip it,
    and :meth:`has_run` says no, so the next ``bench`` over the directory reruns it
    and overwrites its files and manifest (the directory heals).
    """

    def __init__(self, root):
        self.root = Path(root)
        #: manifest path -> (stat of it and of its files, manifest, damage): a file is hashed
        #: again only when its size or mtime changed (other processes may write meanwhile)
        self._seen: dict[Path, tuple] = {}

    # -- writing -------------------------------------------------------------
    def manifest_path(self, run_id: str) -> Path:
        return self.root / "_runs" / f"{run_id}.json"

    def has_run(self, run_id: str) -> bool:
        """Whether an intact run with this id exists (so a sweep may skip it)."""
        path = self.manifest_path(run_id)
        if not path.is_file():
            return False
        manifest, damage = self._inspect_manifest(path)
        return damage is None

    def run_path(self, table: str, run_id: str, city: str, planner: str) -> Path:
        return self.root / table / f"city={city}" / f"planner={planner}" / f"run-{run_id}.parquet"

    def city_path(self, city: str, seed: int, city_id: str) -> Path:
        return self.root / "cities" / f"city={city}" / f"seed-{seed}-{city_id}.parquet"

    def write_run(self, run_id: str, config: dict, city: str, planner: str, tables: dict[str, pd.DataFrame],
                  resources: dict | None = None) -> None:
        """Write one run's tables, then its manifest (with each file's size and SHA-256).

        ``resources`` (e.g. ``peak_rss_mb``, :mod:`uavfire.resources`) goes into the manifest
        as it is: what the run cost, not part of its results. A ``timings_s`` dict in it gets
        ``write_s``: the seconds spent here on the tables (conversion, Parquet, digests).

        ``tables`` maps each of :data:`RUN_TABLES` to a DataFrame with exactly the
        columns of its :mod:`uavfire.schema` schema (partition columns, if present,
        are dropped: they are taken from ``city`` and ``planner``).
        """
        t_write = time.perf_counter()
        missing = set(RUN_TABLES) - set(tables)
        if missing:
            raise ValueError(f"write_run needs every table of {RUN_TABLES}; missing {sorted(missing)}")
        prov = provenance(config)
        meta = {k.encode(): v.encode() for k, v in prov.items()}
        arrow = {name: schema.to_arrow(name, tables[name]) for name in RUN_TABLES}  # refuse bad rows before writing
        files, digests = {}, {}
        for name in RUN_TABLES:
            path = self.run_path(name, run_id, city, planner)
            _atomic_parquet(arrow[name].replace_schema_metadata({**(arrow[name].schema.metadata or {}), **meta}), path)
            files[name] = str(path.relative_to(self.root))
            digests[name] = file_digest(path)
        if resources and isinstance(resources.get("timings_s"), dict):
            resources = {**resources, "timings_s": {**resources["timings_s"],
                                                    "write_s": round(time.perf_counter() - t_write, 4)}}
        manifest = {"run_id": run_id, "config_hash": experiment_hash(config), "city": city, "planner": planner,
                    "files": files, "digests": digests, "config": config, "model_version": MODEL_VERSION,
                    **{k: prov[k] for k in ("uavfire.version", "uavfire.git_revision")}, **(resources or {})}
        write_text(json.dumps(manifest, indent=1, sort_keys=True, default=str), self.manifest_path(run_id))

    def write_city(self, city: str, seed: int, city_id: str, buildings: pd.DataFrame, config: dict) -> Path:
        """Write a city's buildings table once per (city, seed, city config).

        ``city_id`` (the hash of the city config) is the rows' ``config_hash``. Jobs of one
        sweep write the same city at once (the same bytes: a city depends only on its
        type and seed): the first file to land is kept and the others count it as theirs
        (:func:`~uavfire.atomic.create_once`). An existing file that cannot be read is rewritten.
        """
        path = self.city_path(city, seed, city_id)
        damaged = path.exists() and _parquet_damage(path, "cities") is not None
        if damaged or not path.exists():
            cols = [c for c in schema.columns("cities") if c in buildings.columns]
            df = schema.frame("cities", buildings[cols].assign(seed=int(seed), config_hash=city_id), fill=True)
            t = schema.to_arrow("cities", df)
            meta = {**provenance(config), "uavfire.seed": str(seed)}
            t = t.replace_schema_metadata({**(t.schema.metadata or {}), **{k.encode(): v.encode() for k, v in meta.items()}})
            if damaged:
                _atomic_parquet(t, path)
            else:
                create_once(path, lambda tmp: pq.write_table(t, tmp))
        return path

    # -- checking ------------------------------------------------------------
    def _inspect_manifest(self, path: Path) -> tuple[dict | None, Damage | None]:
        run_id = path.stem
        rel = str(path.relative_to(self.root))
        try:
            text = path.read_text()
        except OSError as exc:
            return None, Damage(run_id, rel, f"manifest cannot be read ({exc.strerror})")
        if not text.strip():
            return None, Damage(run_id, rel, "manifest is empty")
        try:
            manifest = json.loads(text)
        except json.JSONDecodeError as exc:
            return None, Damage(run_id, rel, f"manifest is truncated or not JSON ({exc.msg} at char {exc.pos})")
        files = manifest.get("files") if isinstance(manifest, dict) else None
        if not isinstance(files, dict) or set(RUN_TABLES) - set(files) or "config" not in manifest:
            return None, Damage(run_id, rel, f"manifest lacks 'config' or a file of each table {RUN_TABLES}")
        version = manifest.get("model_version", 1)
        if version != MODEL_VERSION:
            return None, Damage(run_id, rel, f"written by a uavfire that measured with model version {version}; this one "
                                             f"measures with {MODEL_VERSION} (uavfire.results.MODEL_VERSION): rerun it")
        digests = manifest.get("digests") or {}
        for table in RUN_TABLES:
            f = self.root / files[table]
            frel = str(files[table])
            if not f.is_file():
                return None, Damage(run_id, frel, "data file named by the manifest is missing")
            want = digests.get(table)
            if want is not None:
                if f.stat().st_size != want.get("bytes"):
                    return None, Damage(run_id, frel, f"{f.stat().st_size} bytes, the manifest recorded "
                                                      f"{want.get('bytes')} (truncated or overwritten)")
                if file_digest(f)["sha256"] != want.get("sha256"):
                    return None, Damage(run_id, frel, "SHA-256 differs from the manifest's (corrupt)")
            why = _parquet_damage(f, table)
            if why is not None:
                return None, Damage(run_id, frel, why)
        return manifest, None

    def _stat_key(self, path: Path) -> tuple:
        """Size and mtime of a manifest and of the files it names (changes when anything is rewritten)."""
        def st(p):
            try:
                s = p.stat()
                return (str(p), s.st_size, s.st_mtime_ns)
            except OSError:
                return (str(p), None, None)
        key = [st(path)]
        try:
            files = json.loads(path.read_text()).get("files", {})
            key += [st(self.root / f) for f in sorted(files.values())] if isinstance(files, dict) else []
        except (OSError, ValueError, AttributeError):
            pass
        return tuple(key)

    def inspect(self) -> tuple[list[dict], list[Damage]]:
        """``(intact manifests, damaged runs)`` of the directory, as it is now."""
        good, bad = [], []
        d = self.root / "_runs"
        for p in sorted(d.glob("*.json")) if d.is_dir() else []:
            key = self._stat_key(p)
            if p not in self._seen or self._seen[p][0] != key:
                self._seen[p] = (key, *self._inspect_manifest(p))
            _, manifest, damage = self._seen[p]
            (good.append(manifest) if damage is None else bad.append(damage))
        return good, bad

    def damaged(self) -> list[Damage]:
        """The runs that cannot be read (the next ``bench`` with their config reruns them)."""
        return list(self.inspect()[1])

    # -- reading -------------------------------------------------------------
    def runs(self) -> list[dict]:
        """Manifests of the intact runs."""
        return list(self.inspect()[0])

    def load(self, table: str, runs: list[dict] | None = None) -> pd.DataFrame:
        """One table of every intact run, with its partition columns as strings.

        ``cities`` gives the buildings tables of every (city, seed) written (the
        files that cannot be read are left out; :meth:`city_damage` names them).
        ``runs`` (manifests from :meth:`runs`) reads only those runs' files: the report's
        city picture needs one run's trajectories, not the sweep's 7 s of them.
        """
        if table not in schema.SCHEMAS:
            raise ValueError(f"unknown table {table!r}; allowed {tuple(schema.SCHEMAS)}")
        if table == "cities":
            files = [str(p) for p in self._city_files()[0]]
        elif runs is not None:
            files = [str(self.root / r["files"][table]) for r in runs]
        else:
            runs = self.runs()
            if not runs:
                hint = f"; {len(self.damaged())} damaged run(s): {self.damaged()[0]}" if self.damaged() else ""
                raise ResultsError(f"{self.root}: no complete runs found (no intact {self.root / '_runs'}/*.json)"
                                   + hint)
            files = [str(self.root / r["files"][table]) for r in runs]
        if not files:
            return schema.frame(table).assign(**{p: pd.Series([], dtype="string") for p in schema.PARTITIONS[table]})
        import pyarrow.dataset as ds  # readers only: a run writes without it (the cold start, docs/benchmarks.md)

        dataset = ds.dataset(files, format="parquet", partitioning="hive", partition_base_dir=str(self.root / table),
                             schema=schema.dataset_schema(table))
        df = dataset.to_table().to_pandas()
        for c in schema.PARTITIONS[table]:
            df[c] = df[c].astype(str)
        return df

    def _city_files(self) -> tuple[list[Path], list[Damage]]:
        good, bad = [], []
        for p in sorted((self.root / "cities").glob("city=*/seed-*.parquet")):
            why = _parquet_damage(p, "cities")
            (good.append(p) if why is None else bad.append(Damage("-", str(p.relative_to(self.root)), why)))
        return good, bad

    def city_damage(self) -> list[Damage]:
        """City files that cannot be read (rewritten by the next run of that city and seed)."""
        return self._city_files()[1]

    def city(self, city: str, seed: int, cities: pd.DataFrame | None = None) -> pd.DataFrame | None:
        """The buildings table of ``(city, seed)`` (the first city config written), or None.

        ``cities``: the ``cities`` table as :meth:`load` gave it, if the caller holds it
        already (it is filtered instead of read again).
        """
        b = self.load("cities") if cities is None else cities
        b = b[(b["city"] == city) & (b["seed"] == int(seed))]
        if b.empty:
            return None
        return b[b["config_hash"] == b["config_hash"].iloc[0]].reset_index(drop=True)


def _parquet_damage(path: Path, table: str) -> str | None:
    """Why a Parquet file of ``table`` cannot be read (None when it can)."""
    try:
        names = pq.read_schema(path).names
    except (OSError, pa.ArrowException) as exc:
        return f"not a readable Parquet file ({type(exc).__name__}: {exc})"
    missing = [c for c in schema.columns(table) if c not in names]
    if missing:
        return f"columns {missing} of uavfire.schema are missing (written by another version of uavfire)"
    return None
