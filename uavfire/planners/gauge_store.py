"""A disk store of the lattice heuristic's gauges, so a warm process never imports qhull.

A gauge (:func:`uavfire.planners.lattice.gauge`) is the vertex list of a move set's cost
polytope, the heuristic of eq. 16's lattice search, and scipy's qhull computes it. Importing
``scipy.spatial`` costs a process about 0.35 s (it brings ``scipy.special`` and
``scipy.sparse`` with it), on the path of every run to its first plan (docs/benchmarks.md,
"The cold start"), while the gauge itself takes about a millisecond. So, like numba's
``cache=True`` kernels, a gauge is computed once and kept on disk: one ``.npy`` file per
input, named by a digest of everything the result depends on (the moves, the costs, the fold,
the gauge function's own code, the installed scipy's version file, which names its qhull, and
numpy's version), so a changed input, a changed function or an upgraded scipy or numpy never
reads an old file. A process that finds the file loads exactly the array the computing process got.

Where: ``$UAVFIRE_GAUGE_CACHE`` if set (``off`` disables the store), else ``uavfire-gauges``
in ``$NUMBA_CACHE_DIR`` when that is set (a cluster's shared cache, README "Scale-out"), else
the ``__pycache__`` directory beside this module (ignored by git, where numba keeps its
cache files too; ``make clean`` removes both). A directory that
cannot be written, or a file that cannot be read back as a finite ``(k, 3)`` float array, only
costs the computation: the store is an optimisation, never a source of error.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
from pathlib import Path

import numpy as np

from uavfire.atomic import atomic_path

#: the environment variable naming the store's directory (``off``: no store)
ENV = "UAVFIRE_GAUGE_CACHE"
#: bump when the stored format changes
FORMAT = b"uavfire-gauge-1"


def store_dir() -> Path | None:
    """The directory of the stored gauges, None when the store is off."""
    env = os.environ.get(ENV)
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "none") else Path(env)
    numba_dir = os.environ.get("NUMBA_CACHE_DIR")
    if numba_dir:
        return Path(numba_dir) / "uavfire-gauges"
    return Path(__file__).resolve().parent / "__pycache__" / "gauges"


@functools.lru_cache(maxsize=1)
def _scipy_version_text() -> bytes:
    """The installed scipy's ``version.py`` (version and git revision), read without importing scipy."""
    try:
        spec = importlib.util.find_spec("scipy")
        return Path(spec.submodule_search_locations[0], "version.py").read_bytes()
    except (AttributeError, ImportError, IndexError, OSError, TypeError):
        return b"scipy: unknown"


def digest(func, moves: np.ndarray, costs: np.ndarray, fold_z: bool) -> str:
    """Hex digest of a gauge's inputs, of ``func``'s code (its bytecode, constants and names)
    and of the installed scipy's and numpy's versions (qhull's input and the gauge's own
    arithmetic are numpy's)."""
    h = hashlib.sha256(FORMAT)
    h.update(_scipy_version_text())
    h.update(f"numpy {np.__version__}".encode())
    _hash_code(h, func.__code__)
    for a in (np.ascontiguousarray(moves), np.ascontiguousarray(costs, dtype=np.float64)):
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    h.update(b"fold" if fold_z else b"full")
    return h.hexdigest()[:32]


def _hash_code(h, code) -> None:
    """Feed ``code``'s bytecode and constants to ``h``, nested code objects by their own content
    (a code object's ``repr`` holds its address, which differs in every process)."""
    h.update(code.co_code)
    for c in code.co_consts:
        if hasattr(c, "co_code"):
            _hash_code(h, c)
        else:
            h.update(repr(c).encode())
    h.update(repr(code.co_names).encode())


def load(key: str) -> np.ndarray | None:
    """The stored gauge of ``key``, or None (no store, no file, or a file that is not a gauge)."""
    d = store_dir()
    if d is None:
        return None
    try:
        w = np.load(d / f"{key}.npy", allow_pickle=False)
    except (OSError, ValueError, EOFError):
        return None
    if w.dtype != np.float64 or w.ndim != 2 or w.shape[1] != 3 or not np.isfinite(w).all():
        return None
    return np.ascontiguousarray(w)


def save(key: str, w: np.ndarray) -> None:
    """Store ``w`` under ``key`` (atomically: a reader sees the whole file or none); errors are ignored."""
    d = store_dir()
    if d is None:
        return
    try:
        with atomic_path(d / f"{key}.npy") as tmp, open(tmp, "wb") as f:
            np.save(f, np.ascontiguousarray(w, dtype=np.float64), allow_pickle=False)
    except OSError:
        pass
