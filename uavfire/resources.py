"""What a process may allocate (the grid cap, the memory available) and the peak resident
memory of one run, for the results (issue 12: <= 1 GB per large-city job).

The cap and the available memory live here, not in :mod:`uavfire.grid`, because the config
checks read them before any work (:meth:`uavfire.city.config.CityConfig.check_size`): this
module imports nothing beyond the standard library, so a bad value is refused without numba.

A multirun's worker processes run many jobs one after another (joblib reuses them), so the
process's lifetime peak (``ru_maxrss``) would charge a small-city run with an earlier
large-city one. On Linux the peak (``VmHWM``) can be reset: writing ``5`` to
``/proc/self/clear_refs`` sets it to the current resident size. Elsewhere, or where that
file is not writable, the lifetime peak is what can be measured, and the manifest says so.
"""

from __future__ import annotations

import gc
import resource
import sys
from pathlib import Path

#: The largest grid uavfire builds (a city) or reads (a MovingAI map): four times the
#: ``large`` preset's 100.8 M voxels. A bigger one is refused before it is allocated.
MAX_VOXELS = 400_000_000


def available_bytes() -> int:
    """Memory available to this process (MemAvailable), or a large number if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for row in f:
                if row.startswith("MemAvailable:"):
                    return int(row.split()[1]) * 1024
    except OSError:
        pass
    return 1 << 62


_STATUS = Path("/proc/self/status")
_CLEAR_REFS = Path("/proc/self/clear_refs")


def reset_peak_rss() -> bool:
    """Reset the process's peak resident size to its current size; False where it cannot be."""
    try:
        _CLEAR_REFS.write_text("5")
    except OSError:
        return False
    return True


def _status_mb(field: str) -> float | None:
    """A ``/proc/self/status`` memory field (``VmRSS``, ``VmHWM``; kB there), MiB; None where unknown."""
    try:
        for line in _STATUS.read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def rss_mb() -> float | None:
    """Resident memory now, MiB (Linux ``VmRSS``); None where unknown."""
    return _status_mb("VmRSS")


def peak_rss_mb() -> float:
    """Peak resident memory since the last :func:`reset_peak_rss` (or since start), MiB."""
    peak = _status_mb("VmHWM")
    if peak is not None:
        return peak
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024.0  # bytes on macOS, kB elsewhere


def process_age_s() -> float | None:
    """Seconds since this process started (Linux: ``/proc/self/stat``), None where unknown.

    For the cold-start figure of a run's manifest (``timings_s.first_plan_s``): the
    interpreter's start, the imports and the numba cache loads all count.
    """
    import os

    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        start_ticks = int(fields[19])  # field 22 of proc(5), after pid and (comm)
        uptime_s = float(Path("/proc/uptime").read_text().split()[0])
        return max(0.0, uptime_s - start_ticks / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return None


#: whether :func:`hold_gc` stopped the cyclic garbage collector (and :func:`release_gc` has not restarted it)
_GC_HELD = False


def hold_gc() -> None:
    """Stop the cyclic garbage collector until :func:`release_gc` (the cold start of a run).

    ``python -m uavfire.bench`` imports and composes some 10^5 objects that live as long as the
    process; the collections that walk them while they are made cost it about 0.2 s before its
    first plan (docs/benchmarks.md). Called by the command only, never on import.
    """
    global _GC_HELD
    if gc.isenabled():
        gc.disable()
        _GC_HELD = True


def release_gc() -> None:
    """Restart the collector :func:`hold_gc` stopped (a no-op otherwise).

    Everything made meanwhile (modules, classes, schemas: alive until the process ends) is
    frozen (:func:`gc.freeze`), so later collections never walk it. The garbage among it, about
    12,000 of 132,000 objects after a composition (1.5 MB, Hydra's defaults-tree nodes), is
    frozen with it instead of collected first: that collection walked all 132,000 and took
    0.10-0.17 s of the cold start (docs/benchmarks.md), for memory the allocator would have kept
    (the resident size did not fall).
    """
    global _GC_HELD
    if _GC_HELD:
        _GC_HELD = False
        gc.freeze()
        gc.enable()
