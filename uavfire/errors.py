"""Errors and range checks: the bottom of the house (imports nothing of uavfire's).

Every config schema, CLI and wrapper raises :class:`ConfigError` for a bad input,
with a message naming the key, the value and what is allowed; the entry points turn
it into exit status 2 before any work starts.
"""

from __future__ import annotations

import math


class ConfigError(ValueError):
    """A config value or input that is not allowed; the message names the key."""


class ResultsError(ValueError):
    """A results directory that cannot be used; the message names the path.

    Raised by :mod:`uavfire.results` (which re-exports it); defined here so that the
    commands can catch it without importing pandas and pyarrow first."""


def check(cond: bool, key: str, value, allowed: str) -> None:
    """Raise :class:`ConfigError` naming ``key``, ``value`` and what is allowed."""
    if not cond:
        raise ConfigError(f"{key}={value!r} is not allowed; {allowed}")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_range(key: str, value, lo: float | None = None, hi: float | None = None, *,
                lo_open: bool = False, hi_open: bool = False) -> None:
    """Require a finite number within ``[lo, hi]`` (an end is open with ``lo_open`` / ``hi_open``).

    NaN and +-inf are always refused: a value that passes here never turns into an
    infinite loop or an unbounded allocation later.
    """
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    allowed = f"must be a finite number in {'(' if lo_open else '['}{lo_s}, {hi_s}{')' if hi_open else ']'}"
    ok = _is_number(value) and math.isfinite(value)
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if ok and hi is not None:
        ok = value < hi if hi_open else value <= hi
    check(ok, key, value, allowed)


def check_int(key: str, value, lo: int | None = None, hi: int | None = None) -> None:
    """Require an integer within ``[lo, hi]``."""
    lo_s = "-inf" if lo is None else str(lo)
    hi_s = "inf" if hi is None else str(hi)
    ok = isinstance(value, int) and not isinstance(value, bool)
    if ok and lo is not None:
        ok = value >= lo
    if ok and hi is not None:
        ok = value <= hi
    check(ok, key, value, f"must be an integer in [{lo_s}, {hi_s}]")
