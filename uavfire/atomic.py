"""Atomic file writes: every file uavfire writes appears whole or not at all.

Each writer writes to a hidden temporary name in the target directory and renames
it over the target (``os.replace`` is atomic on one file system), so a crash or a
failed write never leaves a half file; the temporary is removed on failure.
Readers of the results store ignore hidden files (pyarrow skips names starting
with ``.`` or ``_``).
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it replaces ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(text: str, path) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def save_figure(fig, path, dpi: int = 120) -> Path:
    """Save a matplotlib figure atomically (format from the extension) and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


TABLE_FORMATS = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}


def write_frame(df, path) -> Path:
    """Write a DataFrame atomically, Parquet or CSV by the extension (:data:`TABLE_FORMATS`)."""
    path = Path(path)
    fmt = TABLE_FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(f"{path}: unknown table extension {path.suffix!r}; allowed {', '.join(TABLE_FORMATS)}")
    with atomic_path(path) as tmp:
        if fmt == "parquet":
            df.to_parquet(tmp, index=False)
        else:
            df.to_csv(tmp, index=False)
    return path
