"""Compile time of every hot path, reported apart from the timed benchmarks.

The other benchmarks compile (or load from the numba cache) before their timed
rounds. This one measures what they leave out: in a fresh interpreter with an
empty ``NUMBA_CACHE_DIR`` (what CI pays on a clean clone), each hot path is called
twice on the same small input; the first call minus the second, in CPU seconds,
is its compile time (numba compiles on first call; the ``import`` row is the
import itself). A second interpreter on the now-filled cache
gives the cached-load time. Not in the gate: compile time depends on the LLVM
build more than on our code, and the gate's job is the code's speed.

Run alone: ``.venv/bin/python -m pytest benchmarks/bench_compile.py --benchmark-only -s``;
``python benchmarks/bench_compile.py`` prints the stages of one interpreter.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve()


def stages(movingai_dir: Path) -> dict[str, dict[str, float]]:
    """Per hot path: CPU seconds of its first and second call in this interpreter.

    CPU time (``time.process_time``), as in the gate: compiling is CPU work, and
    the wall clock of a loaded machine would add the waits for a core.
    """
    clock = time.process_time
    t = clock()
    from uavfire.city import build_city
    from uavfire.config import compose, resolve
    from uavfire.experiment import airspace, city_scenario
    from uavfire.fire import sample_fires
    from uavfire.fleet import FleetConfig, plan_fleet
    from uavfire.fleet.check import check_separation
    from uavfire.io.movingai import read_benchmark
    from uavfire.planners import make_planner
    from uavfire.problem import Problem
    from uavfire.smoothing import smooth_path

    out = {"import": {"first_s": clock() - t, "second_s": 0.0}}
    cfg = resolve(compose(["city=small", "seed=0", "days=1"]))
    grid, scen = read_benchmark(movingai_dir / "Simple.3dmap", movingai_dir / "Simple.3dmap.3dscen")
    q = Problem(grid, scen[100].start, scen[100].goal)
    fleet_cfg = FleetConfig(size=2, smooth=False, launch_interval_s=0.0)
    kept = {}

    def planner(name, *over):
        return make_planner(resolve(compose([f"planner={name}", *over])).planner)

    def city():
        kept["city"] = build_city(cfg.city, 0)

    def scene():  # the scenario (city + fires) and the planning grid (inflation)
        kept["sc"] = city_scenario(cfg, 0)
        kept["air"] = airspace(cfg, kept["sc"])
        kept["city_q"] = Problem(kept["air"].plan_grid, kept["sc"].base, kept["sc"].missions[0].goal)

    def fleet(method):
        air, sc = kept["air"], kept["sc"]
        c = FleetConfig(size=2, smooth=False, launch_interval_s=0.0, method=method)
        kept["fr"] = plan_fleet(air.plan_grid, sc.base, sc.missions[0].goal, air.uav, c, kept["astar"])

    def astar():
        kept["astar"] = planner("astar")
        kept["astar"].plan(q)

    def separation():
        air = kept["air"]
        check_separation([lg.trajectory(air.plan_grid, air.uav) for lg in kept["fr"].legs], fleet_cfg.d_min_m,
                         air.plan_grid)

    def smoothing():
        air = kept["air"]
        for lg in kept["fr"].legs:
            smooth_path(air.plan_grid, lg.path, air.uav, lg.wait_s, lg.ready_s)

    # in this order each stage compiles only its own kernels (the fleets reuse A*'s)
    calls = {
        "city_and_voxelise": city,
        "fire_sampling": lambda: sample_fires(kept["city"], cfg.fire, 0, 1.0),
        "scenario_and_inflate": scene,
        "astar": astar,
        "improved_astar": lambda: planner("improved_astar").plan(q),
        "rrt_star": lambda: planner("rrt_star", "planner.max_iterations=200").plan(kept["city_q"]),
        "apf": lambda: planner("apf").plan(kept["city_q"]),
        "fleet_resolve": lambda: fleet("resolve"),
        "separation_check": separation,
        "smoothing": smoothing,
        "fleet_sipp": lambda: fleet("sipp"),
    }
    for name, fn in calls.items():
        t = clock()
        fn()
        first = clock() - t
        t = clock()
        fn()
        out[name] = {"first_s": first, "second_s": clock() - t}
    return out


def _interpreter(cache_dir: str, movingai_dir: Path) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    proc = subprocess.run([sys.executable, str(HERE), str(movingai_dir)], env=env, capture_output=True, text=True,
                          timeout=1800)
    if proc.returncode != 0:
        pytest.fail(f"cold-start interpreter failed:\n{proc.stderr[-4000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_compile_time_per_hot_path(benchmark, movingai_dir):
    with tempfile.TemporaryDirectory() as cache:
        res = {}

        def both():
            res["cold"] = _interpreter(cache, movingai_dir)
            res["warm"] = _interpreter(cache, movingai_dir)

        benchmark.pedantic(both, rounds=1, iterations=1)
    cold, warm = res["cold"], res["warm"]
    rows = {k: {"compile_s": max(0.0, v["first_s"] - v["second_s"]), "cached_load_s":
                max(0.0, warm[k]["first_s"] - warm[k]["second_s"])} for k, v in cold.items()}
    benchmark.extra_info.update(rows)
    print("\ncold compile (empty numba cache) and cached load, per hot path, CPU s of the first call minus the second:")
    for k, v in rows.items():
        print(f"  {k:20s} compile {v['compile_s']:6.2f} s   cached load {v['cached_load_s']:5.2f} s")
    print(f"  total compile {sum(v['compile_s'] for v in rows.values()):.1f} s, "
          f"cached {sum(v['cached_load_s'] for v in rows.values()):.1f} s")
    assert set(rows) >= {"city_and_voxelise", "astar", "rrt_star", "apf", "fleet_sipp", "smoothing"}


if __name__ == "__main__":
    print(json.dumps(stages(Path(sys.argv[1]))))


#: issue 12: with a warm numba cache, a one-run command reaches its first plan in under this
COLD_START_TARGET_S = 3.0
COLD_START_ARGS = ["planner=improved_astar", "city=dual", "reps=1", "days=1"]


def test_cold_start_to_first_plan(benchmark, tmp_path):
    """``python -m uavfire.bench planner=improved_astar city=dual reps=1 days=1`` from process
    start to its first plan, with a warm numba cache (the environment's ``NUMBA_CACHE_DIR``,
    filled by an untimed first run). Read from the run's manifest (``timings_s``,
    docs/results.md): ``first_plan_s`` (wall, process start to the end of the first, untimed
    mission), ``first_plan_cpu_s`` (the same span in CPU seconds: what a loaded machine does not
    inflate), and the stages before it: ``startup_s`` (interpreter, imports, config), ``city_s``,
    ``airspace_s``, ``warmup_s`` (numba cache loads and the first mission)."""
    def once(k):
        out = tmp_path / f"run{k}"
        p = subprocess.run([sys.executable, "-m", "uavfire.bench", *COLD_START_ARGS, f"out={out}"],
                           capture_output=True, text=True, cwd=tmp_path)
        assert p.returncode == 0, p.stderr
        (man,) = [json.loads(f.read_text()) for f in (out / "_runs").glob("*.json")]
        return man["timings_s"]

    once(0)  # fills the numba cache (and the OS file cache) like any earlier run would
    runs = []
    benchmark.pedantic(lambda: runs.append(once(len(runs) + 1)), rounds=3, iterations=1)
    keys = ("first_plan_s", "first_plan_cpu_s", "startup_s", "city_s", "airspace_s", "warmup_s")
    med = {k: float(sorted(r[k] for r in runs)[len(runs) // 2]) for k in keys}
    benchmark.extra_info.update(**med, target_s=COLD_START_TARGET_S, args=COLD_START_ARGS)
    print(f"\ncold start to the first plan (median of {len(runs)}): {med['first_plan_s']:.2f} s wall, "
          f"{med['first_plan_cpu_s']:.2f} s CPU (target < {COLD_START_TARGET_S} s); startup {med['startup_s']:.2f} s, "
          f"city {med['city_s']:.2f} s, airspace {med['airspace_s']:.2f} s, first mission {med['warmup_s']:.2f} s")
