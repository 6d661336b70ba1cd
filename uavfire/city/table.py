"""The buildings table: schema, validation and atomic Parquet / CSV I/O.

A city is first a table ("imported in tabular form", paper section 5.2.1), one row
per building:

========== ======= ==========================================================
column     dtype   meaning
========== ======= ==========================================================
id         int64   unique building id
x_m, y_m   float64 centre of the rectangular footprint, world metres
width_m    float64 footprint edge along x (east), metres, > 0
depth_m    float64 footprint edge along y (north), metres, > 0
height_m   float64 roof height above ground, metres, > 0
type       str     commercial, highrise_residential, single_storey or villa
cluster    int64   index of the owning cluster (-1: none, for imported cities)
========== ======= ==========================================================

Files are chosen by extension (``.parquet`` / ``.pq`` or ``.csv``) and written to
a temporary name in the target directory, then renamed, so a crash never leaves
a half-written table.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from uavfire.atomic import TABLE_FORMATS, write_frame
from uavfire.city.layout import BUILDING_TYPES

COLUMNS = ["id", "x_m", "y_m", "width_m", "depth_m", "height_m", "type", "cluster"]
_INT = ("id", "cluster")
_FLOAT = ("x_m", "y_m", "width_m", "depth_m", "height_m")
_POSITIVE = ("width_m", "depth_m", "height_m")
_SUFFIXES = TABLE_FORMATS


class TableError(ValueError):
    """A buildings or events table that is malformed; the message names the column and value."""


def table_format(path) -> str:
    """``"parquet"`` or ``"csv"`` from the file extension."""
    suffix = Path(path).suffix.lower()
    if suffix not in _SUFFIXES:
        raise TableError(f"{path}: unknown table extension {suffix!r}; use .parquet, .pq or .csv")
    return _SUFFIXES[suffix]


def _row_id(df: pd.DataFrame, i: int) -> str:
    return f"row {i}" + (f" (id={df['id'].iloc[i]!r})" if "id" in df.columns else "")


def validate_buildings(df: pd.DataFrame, source: str = "buildings table") -> pd.DataFrame:
    """Check a buildings table and return it with the canonical columns and dtypes.

    Raises
    ------
    TableError
        Naming the first offending column and value: a missing column, a
        non-numeric, non-finite or non-positive size, an unknown ``type`` or a
        duplicate ``id``.
    """
    if not isinstance(df, pd.DataFrame):
        raise TableError(f"{source}: expected a pandas DataFrame, got {type(df).__name__}")
    for col in COLUMNS:
        if col not in df.columns:
            raise TableError(f"{source}: missing column {col!r}; required columns: {', '.join(COLUMNS)}")
    out = {}
    for col in _INT + _FLOAT:
        s = pd.to_numeric(df[col], errors="coerce")
        bad = s.isna().to_numpy() | ~np.isfinite(s.to_numpy(dtype=np.float64, na_value=np.nan))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise TableError(f"{source}: column {col!r} has non-numeric or non-finite value {df[col].iloc[i]!r} at {_row_id(df, i)}")
        v = s.to_numpy(dtype=np.float64)
        if col in _INT:
            frac = v != np.round(v)
            if frac.any():
                i = int(np.flatnonzero(frac)[0])
                raise TableError(f"{source}: column {col!r} must hold integers; got {df[col].iloc[i]!r} at {_row_id(df, i)}")
            out[col] = v.astype(np.int64)
        else:
            out[col] = v
    for col in _POSITIVE:
        bad = out[col] <= 0
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise TableError(f"{source}: column {col!r} has non-positive value {out[col][i]!r} at {_row_id(df, i)}; sizes must be > 0 m")
    types = df["type"].astype(str).to_numpy()
    unknown = ~np.isin(types, BUILDING_TYPES)
    if unknown.any():
        i = int(np.flatnonzero(unknown)[0])
        raise TableError(f"{source}: column 'type' has unknown value {types[i]!r} at {_row_id(df, i)}; allowed: {', '.join(BUILDING_TYPES)}")
    ids = out["id"]
    if len(np.unique(ids)) != len(ids):
        u, c = np.unique(ids, return_counts=True)
        raise TableError(f"{source}: column 'id' has duplicate value {int(u[c > 1][0])}")
    out["type"] = types
    return pd.DataFrame({c: out[c] for c in COLUMNS})


def _atomic_write(df: pd.DataFrame, path: Path) -> None:
    table_format(path)  # the table's own error for a bad extension
    write_frame(df, path)


def write_table(df: pd.DataFrame, path) -> Path:
    """Write any table atomically (Parquet or CSV by extension); returns the path."""
    path = Path(path)
    table_format(path)  # fail on a bad extension before touching the disk
    _atomic_write(df, path)
    return path


def write_buildings(df: pd.DataFrame, path) -> Path:
    """Validate and write a buildings table atomically (Parquet or CSV by extension)."""
    path = Path(path)
    table_format(path)
    return write_table(validate_buildings(df, source=str(path)), path)


def read_table(path) -> pd.DataFrame:
    """Read a Parquet or CSV table (floats read back bit-exact from CSV)."""
    path = Path(path)
    fmt = table_format(path)
    if not path.is_file():
        raise TableError(f"{path}: no such file")
    if fmt == "parquet":
        return pd.read_parquet(path)
    return pd.read_csv(path)  # the default parser round-trips float64 (tested)


def read_buildings(path) -> pd.DataFrame:
    """Read and validate a buildings table (see :func:`validate_buildings`)."""
    return validate_buildings(read_table(path), source=str(path))
