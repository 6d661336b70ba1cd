"""``python -m uavfire.city city=dual seed=0 out=DIR``: one scenario to files.

Writes ``DIR/cities/{city}_seed{seed}_buildings.parquet``, ``..._fires.parquet``,
``..._heights.png`` and ``..._risk.png``. Arguments are Hydra overrides of
``conf/config.yaml`` (``city=``, ``fire=``, ``seed=``, ``days=``, ``out=``, any
``city.KEY=VALUE``); ``-q`` prints only warnings and errors, ``-v`` debug lines too. Every check runs before any work, and nothing is written
unless the whole scenario was built.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from uavfire import log as ulog

log = logging.getLogger(__name__)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)  # the help text, not a log line
        return 0
    quiet, verbose = ("-q" in argv or "--quiet" in argv), ("-v" in argv or "--verbose" in argv)
    argv = [a for a in argv if a not in ("-q", "--quiet", "-v", "--verbose")]
    ulog.configure(level="WARNING" if quiet else "DEBUG" if verbose else "INFO")
    from uavfire.atomic import check_dir_writable
    from uavfire.config import compose, resolve
    from uavfire.errors import ConfigError, check

    try:
        cfg = resolve(compose(argv))
        check(cfg.map is None, "map", cfg.map, "is for python -m uavfire.bench; this command builds a city (city=NAME)")
        out = check_dir_writable("out", cfg.out, Path(cfg.out) / "cities")
    except ConfigError as exc:
        log.error("%s", exc)
        return 2
    except Exception as exc:  # Hydra's override / schema errors
        log.error("%s: %s", type(exc).__name__, exc)
        return 2

    from uavfire.city import build_city
    from uavfire.city.plot import plot_heights, plot_risk
    from uavfire.city.table import write_buildings, write_table
    from uavfire.fire import risk_map, sample_fires

    try:
        city = build_city(cfg.city, cfg.seed)
        fires = sample_fires(city, cfg.fire, cfg.seed, cfg.days)
        risk = risk_map(city, cfg.fire)
    except ValueError as exc:
        log.error("%s", exc)
        return 2
    stem = f"{city.city_type}_seed{cfg.seed}"
    paths = [
        write_buildings(city.buildings, out / f"{stem}_buildings.parquet"),
        write_table(fires, out / f"{stem}_fires.parquet"),
        plot_heights(city, out / f"{stem}_heights.png"),
        plot_risk(city, risk, fires, out / f"{stem}_risk.png"),
    ]
    nz, ny, nx = city.grid.shape
    log.info("%s seed %s: %d buildings, grid %dx%dx%d (%.1f M voxels), base voxel %s, %d fires", city.city_type,
             cfg.seed, len(city.buildings), nx, ny, nz, city.grid.occ.size / 1e6, city.base_voxel, len(fires))
    for p in paths:
        log.info("  wrote %s", p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
