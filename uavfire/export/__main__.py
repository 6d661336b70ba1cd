"""``python -m uavfire.export RESULTS --city C --planner P --seed S --fire F --format plan|wpl --out DIR``.

Writes one mission file per UAV of fire F (or of ``--uav K`` only) of the run
(city C, planner P, seed S) in the results directory RESULTS:
``DIR/<city>_<planner>_seed<S>_fire<F>_uav<K>.plan`` (QGroundControl) or
``.waypoints`` (MAVLink ``QGC WPL 110``). Waypoints are the flown trajectory thinned
by Douglas-Peucker to ``--tolerance-m`` (default 1 m); see docs/export.md.

Bad input (a city, planner, seed, fire or UAV the results do not hold, a bad
origin, an OSM source that cannot be read, an output path that is a file) is
reported with what is allowed, exit status 2, and nothing is written.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from uavfire.atomic import write_text
from uavfire import log as ulog
from uavfire.errors import ConfigError, check
from uavfire.export import city_frame, leg_mission, load_fire, plan_text, wpl_text
from uavfire.export.formats import FIRMWARE
from uavfire.export.mission import RETURN_MODES
from uavfire.export.thin import TOLERANCE_M
from uavfire.results import ResultsError

log = logging.getLogger(__name__)

SUFFIX = {"plan": ".plan", "wpl": ".waypoints"}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m uavfire.export", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", metavar="RESULTS", help="results directory (out= of uavfire.bench)")
    p.add_argument("--city", required=True, help="city as in the results (small, dual, large, osm-helsinki, ...)")
    p.add_argument("--planner", required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--fire", type=int, required=True, help="fire_id within the run")
    p.add_argument("--format", choices=sorted(SUFFIX), required=True)
    p.add_argument("--out", required=True, metavar="DIR", help="directory for the mission files (created)")
    p.add_argument("--uav", type=int, default=None, help="one UAV only (default: the whole fleet, one file each)")
    p.add_argument("--run", default=None, metavar="RUN_ID", help="the run, when several configs share the seed")
    p.add_argument("--tolerance-m", type=float, default=TOLERANCE_M, help="Douglas-Peucker tolerance (m)")
    p.add_argument("--return", dest="return_mode", choices=RETURN_MODES, default="path",
                   help="way home: the path reversed then NAV_LAND (default), or RETURN_TO_LAUNCH")
    p.add_argument("--firmware", choices=sorted(FIRMWARE), default="ardupilot", help=".plan firmwareType")
    return p


def export(args) -> list[Path]:
    """Build every file in memory, then write them; raises ConfigError on bad input."""
    check(args.tolerance_m > 0 and args.tolerance_m == args.tolerance_m, "--tolerance-m", args.tolerance_m, "must be > 0 m")
    out = Path(args.out)
    check(not out.exists() or out.is_dir(), "--out", args.out, "is a file; it must be a directory (created if missing)")
    fire = load_fire(args.results, args.city, args.planner, args.seed, args.fire, args.run)
    uavs = sorted(int(u) for u in fire.trajectories["uav"].unique())
    if args.uav is not None:
        check(args.uav in uavs, "--uav", args.uav, f"fire {args.fire} has flown trajectories for UAVs: "
              f"{', '.join(map(str, uavs))}")
        uavs = [args.uav]
    frame = city_frame(fire.config["city"])
    on_station_s = float((fire.config.get("fleet") or {}).get("on_station_s", 0.0))
    cruise = float((fire.config.get("uav") or {}).get("cruise_mps", 23.0))
    files = []
    for u in uavs:
        t = fire.trajectories[fire.trajectories["uav"] == u].sort_values("t_s", kind="stable")
        leg = leg_mission(t["t_s"].to_numpy(), t[["x_m", "y_m", "z_m"]].to_numpy(), frame, fire_id=fire.fire_id,
                          uav=u, tolerance_m=args.tolerance_m, on_station_s=on_station_s, return_mode=args.return_mode)
        text = (plan_text(leg, cruise_mps=cruise, hover_mps=cruise, firmware=args.firmware) if args.format == "plan"
                else wpl_text(leg))
        name = f"{fire.city}_{fire.planner}_seed{fire.seed}_fire{fire.fire_id}_uav{u}{SUFFIX[args.format]}"
        files.append((out / name, text, leg))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out={args.out!r} cannot be created: {exc.strerror}") from None
    for path, text, leg in files:
        write_text(text, path)
        log.info("wrote %s: %d items (%d waypoints out), take-off at t = %.1f s", path, len(leg.items),
                 len(leg.thinned_m), leg.takeoff_s)
    return [f[0] for f in files]


def main(argv: list[str] | None = None) -> int:
    p = parser()
    ulog.add_arguments(p)
    args = p.parse_args(argv)  # exits 2 on a malformed command line
    ulog.configure(args)
    try:
        export(args)
    except (ConfigError, ResultsError) as exc:
        log.error("%s", exc)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
