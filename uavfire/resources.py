"""Peak resident memory of one run, for the results (issue 12: <= 1 GB per large-city job).

A multirun's worker processes run many jobs one after another (joblib reuses them), so the
process's lifetime peak (``ru_maxrss``) would charge a small-city run with an earlier
large-city one. On Linux the peak (``VmHWM``) can be reset: writing ``5`` to
``/proc/self/clear_refs`` sets it to the current resident size. Elsewhere, or where that
file is not writable, the lifetime peak is what can be measured, and the manifest says so.
"""

from __future__ import annotations

import resource
import sys
from pathlib import Path

_STATUS = Path("/proc/self/status")
_CLEAR_REFS = Path("/proc/self/clear_refs")


def reset_peak_rss() -> bool:
    """Reset the process's peak resident size to its current size; False where it cannot be."""
    try:
        _CLEAR_REFS.write_text("5")
    except OSError:
        return False
    return True


def peak_rss_mb() -> float:
    """Peak resident memory since the last :func:`reset_peak_rss` (or since start), MiB."""
    try:
        for line in _STATUS.read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024.0  # bytes on macOS, kB elsewhere
