"""``python -m uavfire.city city=dual seed=0 out=DIR``: one scenario to files.

Writes ``DIR/cities/{city}_seed{seed}_buildings.parquet``, ``..._fires.parquet``,
``..._heights.png`` and ``..._risk.png``. Arguments are Hydra overrides of
``conf/config.yaml`` (``city=``, ``fire=``, ``seed=``, ``days=``, ``out=``, any
``city.KEY=VALUE``). Every check runs before any work, and nothing is written
unless the whole scenario was built.
"""

from __future__ import annotations

import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return 0
    from uavfire.atomic import check_dir_writable
    from uavfire.config import compose, resolve
    from uavfire.errors import ConfigError, check

    try:
        cfg = resolve(compose(argv))
        check(cfg.map is None, "map", cfg.map, "is for python -m uavfire.bench; this command builds a city (city=NAME)")
        out = check_dir_writable("out", cfg.out, Path(cfg.out) / "cities")
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # Hydra's override / schema errors
        print(f"error: {type(exc).__name__}: {exc}", file=sys.stderr)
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
        print(f"error: {exc}", file=sys.stderr)
        return 2
    stem = f"{city.city_type}_seed{cfg.seed}"
    paths = [
        write_buildings(city.buildings, out / f"{stem}_buildings.parquet"),
        write_table(fires, out / f"{stem}_fires.parquet"),
        plot_heights(city, out / f"{stem}_heights.png"),
        plot_risk(city, risk, fires, out / f"{stem}_risk.png"),
    ]
    nz, ny, nx = city.grid.shape
    print(f"{city.city_type} seed {cfg.seed}: {len(city.buildings)} buildings, grid {nx}x{ny}x{nz} "
          f"({city.grid.occ.size / 1e6:.1f} M voxels), base voxel {city.base_voxel}, {len(fires)} fires")  # fmt: skip
    for p in paths:
        print(f"  wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
