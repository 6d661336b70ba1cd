"""Build a city, plan one fire with two planners, draw both flights.

    python examples/plan_one_fire.py --city small --seed 0 --out fire.png

Every step is one call of the Python API (docs/planners.md "Python API").
"""

from __future__ import annotations

import argparse

from uavfire import build_city, draw, fire_problem, plan, sample_fires


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--city", default="small", help="city preset (conf/city/)")
    ap.add_argument("--seed", type=int, default=0, help="scenario seed")
    ap.add_argument("--planners", nargs=2, default=["astar", "improved_astar"], metavar="PLANNER")
    ap.add_argument("--out", default="fire.png", help="picture to write (.png or .pdf)")
    a = ap.parse_args(argv)

    city = build_city(a.city, seed=a.seed)                 # the Monte Carlo city of (type, seed)
    fires = sample_fires(city, days=1.0)                   # one day of its fires
    fire = fires.iloc[0]
    problem = fire_problem(city, fire)                     # base -> the fire's stand-off voxel
    results = {name: plan(problem, name) for name in a.planners}
    for name, r in results.items():
        print(f"{name}: {r.status}, {r.length_m:.1f} m, {r.duration_s:.1f} s flight, "
              f"{r.iterations} iterations, {r.runtime_s * 1e3:.1f} ms")
    draw(city, results, a.out, margin_m=150.0)
    print(f"fire {int(fire.fire_id)} at t={fire.time_s:.0f} s drawn to {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
