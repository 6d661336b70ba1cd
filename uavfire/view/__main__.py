"""``python -m uavfire.view RESULTS --city dual --seed 0 --fire 3 [--planner P ...] --out mission.html``.

Writes one self-contained HTML file (it opens offline in any browser): the mission's
buildings, base, fire and stand-off goals, every UAV's flown trajectory per planner and a
time slider that moves the UAVs. A city, seed, fire or planner that the results do not
hold is named with what they do hold; the exit status is 2 and nothing is written.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from uavfire import log as ulog
from uavfire.errors import ConfigError
from uavfire.results import ResultsError, ResultStore

log = logging.getLogger(__name__)


def _out_path(out: str) -> Path:
    p = Path(out)
    if p.is_dir():
        raise ConfigError(f"--out={out!r} is a directory; give an .html file name")
    if p.suffix.lower() not in (".html", ".htm"):
        raise ConfigError(f"--out={out!r} is not allowed; give a file name ending in .html")
    parent = next((q for q in p.resolve().parents if q.exists()), None)
    if parent is None or not parent.is_dir():
        raise ConfigError(f"--out={out!r} cannot be written: {parent} is not a directory")
    return p


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="uavfire-view", description=__doc__.split("\n\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results_dir", help="a results directory written by uavfire.bench")
    ap.add_argument("--city", required=True, help="city preset of the runs (small, dual, large)")
    ap.add_argument("--seed", type=int, required=True, help="Monte Carlo repetition")
    ap.add_argument("--fire", type=int, required=True, help="fire number within the run (missions.fire_id)")
    ap.add_argument("--planner", action="append", help="a planner to show (repeatable; default: every planner)")
    ap.add_argument("--grid-path", action="store_true", help="also draw each UAV's grid path (before smoothing)")
    ap.add_argument("--frames", type=int, default=120, help="time-slider steps (default 120)")
    ap.add_argument("--margin-m", type=float, default=100.0,
                    help="buildings drawn this far around the mission (m, default 100)")
    ap.add_argument("--out", default="mission.html", help="the HTML file to write (default mission.html)")
    ulog.add_arguments(ap)
    a = ap.parse_args(argv)
    ulog.configure(a)
    from uavfire.view import mission_figure, select, write_html

    try:
        out = _out_path(a.out)
        root = Path(a.results_dir)
        if not root.is_dir():
            raise ConfigError(f"RESULTS={a.results_dir!r} is not a directory")
        view = select(ResultStore(root), a.city, a.seed, a.fire, a.planner, a.grid_path)
        fig = mission_figure(view, frames=a.frames, margin_m=a.margin_m)
    except (ConfigError, ResultsError) as exc:
        log.error("%s", exc)
        return 2
    write_html(fig, out)
    log.info("mission written to %s", out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
