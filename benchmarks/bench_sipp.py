"""SIPP's search rate (states expanded per second), beside the lattice A* on the same legs.

The scene of the gate's fleet benchmark (``bench_hot_paths.py``): the ``small`` city of
seed 0, its first fire, a fleet of 8 UAVs ready at once on the pitch-limited move set
(the city missions' motion model), so the later UAVs search against the earlier ones'
reservations (busy voxels, covers, waits). Timed: the SIPP searches of the 8 legs
(``sipp_plan``, each leg against the reservations of the ones before it, as
``plan_fleet`` gives them), and, in the same run, the exact lattice A* (the planner of
``method=resolve``) from the base to the same 8 goals without reservations.

Reported in ``extra_info``: ``states_per_s`` (SIPP expansions over SIPP seconds, the
issue 12 target: >= 1 M states/s), ``astar_expansions_per_s`` and their ratio (the
machine-independent number), the expansions and the arrivals (the work done is asserted
to be the same in every round).

Also a 26-move search on the synthetic 1000 x 1000 x 60 city of ``bench_fleet.py``
(``method=sipp`` without a move set), the rate of the other kernel path.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from uavfire.config import compose, resolve
from uavfire.experiment import airspace, city_scenario
from uavfire.fleet import FleetConfig, plan_fleet
from uavfire.fleet.sipp import sipp_plan
from uavfire.planners import make_planner
from uavfire.problem import Problem

#: issue 12: SIPP's rate target
TARGET_STATES_PER_S = 1.0e6


@pytest.fixture(scope="module")
def legs():
    """The 8 SIPP legs of the first fire: each with the reservations ``plan_fleet`` searched it against."""
    import uavfire.fleet.sipp as sipp_mod  # plan_fleet imports sipp_plan from it at each SIPP leg

    cfg = resolve(compose(["city=small", "seed=0", "days=7"]))
    sc = city_scenario(cfg, 0)
    air = airspace(cfg, sc)
    m = sorted(sc.missions, key=lambda q: (q.time_s, q.fire_id))[0]
    a = make_planner(resolve(compose(["planner=astar"])).planner)
    fc = FleetConfig(size=8, smooth=False, launch_interval_s=0.0, method="sipp")
    seen = []

    def spy(grid, start, goal, uav, res, owner, ready_s, max_expansions, **kw):
        out = sipp_plan(grid, start, goal, uav, res, owner, ready_s, max_expansions, **kw)
        seen.append((tuple(goal), res.copy(), owner, ready_s, out[1]))
        return out

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sipp_mod, "sipp_plan", spy)
        fr = plan_fleet(air.plan_grid, air.base, m.goal, air.uav, fc, a, motion=air.motion,
                        takeoff_top_z=air.takeoff_top_z)
    assert fr.ok, fr.message
    return air, a, seen


def test_sipp_states_per_s(benchmark, legs):
    air, a, todo = legs
    grid, uav = air.plan_grid, air.uav
    expected = [e for *_x, e in todo]
    stats = {"sipp_s": [], "astar_s": []}
    info = {}

    def one_round():
        t_sipp = 0.0
        exp = []
        arrivals = []
        for goal, res, owner, ready, _e in todo:
            code, e, tp, rt = sipp_plan(grid, air.base, goal, uav, res, owner, ready, motion=air.motion,
                                        takeoff_top_z=air.takeoff_top_z)
            assert code == 0
            t_sipp += rt
            exp.append(e)
            arrivals.append(float(tp.arrival_times_s(grid, uav)[-1]))
        assert exp == expected, "SIPP did different work than plan_fleet's legs"
        t = time.perf_counter()
        a_exp = 0
        for goal, *_x in todo:
            r = a.plan(Problem(grid, air.base, goal, uav, motion=air.motion, takeoff_top_z=air.takeoff_top_z))
            assert r.ok
            a_exp += r.iterations
        stats["astar_s"].append(time.perf_counter() - t)
        stats["sipp_s"].append(t_sipp)
        info.update(expansions=int(sum(exp)), astar_expansions=int(a_exp), arrivals=arrivals)

    benchmark.pedantic(one_round, rounds=5, iterations=1, warmup_rounds=1)
    sipp_s = float(np.median(stats["sipp_s"]))
    astar_s = float(np.median(stats["astar_s"]))
    rate = info["expansions"] / sipp_s
    a_rate = info["astar_expansions"] / astar_s
    benchmark.extra_info.update(
        states_per_s=rate, astar_expansions_per_s=a_rate, sipp_over_astar_rate=rate / a_rate,
        target_states_per_s=TARGET_STATES_PER_S, legs=len(todo), expansions=info["expansions"],
        astar_expansions=info["astar_expansions"], sipp_s=sipp_s, astar_s=astar_s,
        arrivals_s=info["arrivals"])
    print(f"\nSIPP {info['expansions']} states in {sipp_s:.3f} s: {rate / 1e6:.2f} M states/s "
          f"(target {TARGET_STATES_PER_S / 1e6:.0f} M); lattice A* {a_rate / 1e6:.2f} M expansions/s; "
          f"ratio {rate / a_rate:.2f}")


def test_sipp_grid26_states_per_s(benchmark):
    """The 26-move kernel path: 8 UAVs on the synthetic large city of bench_fleet.py."""
    from bench_fleet import BASE, FIRE_GOAL, large_city
    from uavfire.fleet.goals import assign_goals
    from uavfire.fleet.plan import fleet_radius_m
    from uavfire.uav import UAVSpec

    grid = large_city()
    uav = UAVSpec()
    cfg = FleetConfig(size=8, smooth=False, launch_interval_s=0.0, method="sipp")
    goals = assign_goals(grid, FIRE_GOAL, 8, 2 * fleet_radius_m(grid, cfg) + grid.cell_m, cfg.d_min_m, BASE)
    plan_fleet(grid, BASE, (30, 30, 3), uav, FleetConfig(size=2, method="sipp"), None)

    def run():
        return plan_fleet(grid, BASE, goals, uav, cfg, None)

    r = benchmark.pedantic(run, rounds=3, iterations=1, warmup_rounds=1)
    assert r.ok, r.message
    exp = sum(lg.iterations for lg in r.legs)
    secs = sum(lg.deconflict_runtime_s for lg in r.legs)
    benchmark.extra_info.update(states_per_s=exp / secs, expansions=int(exp), sipp_s=secs)
    print(f"\nSIPP grid26, 8 UAVs: {exp} states in {secs:.3f} s: {exp / secs / 1e6:.2f} M states/s")
