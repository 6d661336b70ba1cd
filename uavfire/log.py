"""Logging and progress: what every uavfire command tells its user, through :mod:`logging`.

Modules log to ``logging.getLogger(__name__)``; they never configure logging. The
commands do: ``uavfire-bench`` through Hydra's job logging (``conf/hydra/job_logging/``:
``uavfire``, the default, and ``quiet``; ``hydra.verbose=true`` or
``hydra.verbose=[uavfire.experiment]`` for debug lines), the other commands through
:func:`configure` with ``-q`` / ``-v``. Both send INFO lines to stdout as plain text
(so their outputs can be read by scripts) and warnings and errors to stderr, prefixed
``warning:`` / ``error:``.

:class:`Progress` is the progress of one loop: a bar on a terminal, and a log line
every ``interval_s`` seconds when the output is a file or a pipe.
"""

from __future__ import annotations

import logging
import logging.config
import sys
import time

#: libraries whose INFO lines are noise in a run's output (fontTools reports every PDF font subset)
QUIET_LIBRARIES = ("numba", "matplotlib", "PIL", "fontTools")

#: seconds between two progress lines when stderr is not a terminal
PROGRESS_INTERVAL_S = 30.0


class Formatter(logging.Formatter):
    """INFO as the bare message; other levels prefixed with the level (``error: ...``)."""

    def format(self, record: logging.LogRecord) -> str:
        msg = super().format(record)
        if record.levelno == logging.INFO:
            return msg
        if record.levelno < logging.INFO:
            return f"debug: [{record.name}] {msg}"
        return f"{record.levelname.lower()}: {msg}"


class BelowWarning(logging.Filter):
    """Pass records below WARNING (the stdout handler; stderr takes the rest)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno < logging.WARNING


def config_dict(level: str = "INFO") -> dict:
    """The :func:`logging.config.dictConfig` of every uavfire command (``conf/hydra/job_logging/uavfire.yaml`` mirrors it)."""
    return {
        "version": 1,
        "formatters": {"plain": {"()": "uavfire.log.Formatter", "format": "%(message)s"}},
        "filters": {"below_warning": {"()": "uavfire.log.BelowWarning"}},
        "handlers": {
            "stdout": {"class": "logging.StreamHandler", "formatter": "plain", "filters": ["below_warning"],
                       "stream": "ext://sys.stdout"},
            "stderr": {"class": "logging.StreamHandler", "formatter": "plain", "level": "WARNING",
                       "stream": "ext://sys.stderr"},
        },
        "root": {"level": level, "handlers": ["stdout", "stderr"]},
        # libraries' chatter stays below our lines unless asked for (-v)
        "loggers": {name: {"level": "WARNING"} for name in QUIET_LIBRARIES},
        "disable_existing_loggers": False,
    }


def add_arguments(parser) -> None:
    """``-q/--quiet`` (warnings and errors only) and ``-v/--verbose`` (debug lines) for a command."""
    g = parser.add_mutually_exclusive_group()
    g.add_argument("-q", "--quiet", action="store_true", help="print only warnings and errors")
    g.add_argument("-v", "--verbose", action="store_true", help="print debug lines too")


def configure(args=None, level: str | None = None) -> None:
    """Configure logging for a command from its ``-q`` / ``-v`` (or an explicit level)."""
    if level is None:
        level = "WARNING" if getattr(args, "quiet", False) else "DEBUG" if getattr(args, "verbose", False) else "INFO"
    logging.config.dictConfig(config_dict(level))


def duration(seconds: float) -> str:
    """``4 s``, ``3 min 20 s``, ``2 h 05 min``."""
    s = int(round(max(seconds, 0.0)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def eta(elapsed_s: float, done: int, total: int) -> str:
    """Time left at the mean pace so far (``?`` before the first item is done)."""
    if done <= 0:
        return "?"
    return duration(elapsed_s / done * max(total - done, 0))


class Progress:
    """The progress of one loop over ``total`` items: a tqdm bar on a terminal, else log lines.

    Parameters
    ----------
    iterable : iterable
    total : int
    desc : str
        What is being done (``small seed 0 astar``).
    unit : str
    logger : logging.Logger
    interval_s : float
        Seconds between two lines when not on a terminal (the caller reports the end).
    tty : bool, optional
        Whether to draw a bar (default: whether stderr is a terminal).

    Call :meth:`failed` for an item that failed: lines and the bar count failures.
    """

    def __init__(self, iterable, total: int, desc: str, unit: str = "item", logger: logging.Logger | None = None,
                 interval_s: float = PROGRESS_INTERVAL_S, tty: bool | None = None):
        self.iterable, self.total, self.desc, self.unit = iterable, int(total), desc, unit
        self.log = logger or logging.getLogger("uavfire")
        self.interval_s = float(interval_s)
        self.tty = sys.stderr.isatty() if tty is None else bool(tty)
        self.done = self.failures = 0
        self._bar = None

    def failed(self) -> None:
        self.failures += 1
        if self._bar is not None:
            self._bar.set_postfix(failed=self.failures, refresh=False)

    def line(self, elapsed_s: float) -> str:
        return (f"{self.desc}: {self.done}/{self.total} {self.unit}s, {self.failures} failed, "
                f"{duration(elapsed_s)} elapsed, ETA {eta(elapsed_s, self.done, self.total)}")

    def __iter__(self):
        t0 = time.perf_counter()
        if self.tty:
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=self.desc, unit=self.unit, leave=False)
        last = t0
        try:
            for item in self.iterable:
                yield item
                self.done += 1
                now = time.perf_counter()
                if self._bar is not None:
                    self._bar.update(1)
                elif now - last >= self.interval_s and self.done < self.total:
                    self.log.info(self.line(now - t0))
                    last = now
        finally:
            if self._bar is not None:
                self._bar.close()
