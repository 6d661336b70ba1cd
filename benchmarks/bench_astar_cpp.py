"""Exact A* against a tight C++ A* measured in the same run: a ratio, not an absolute rate.

The machine is shared and noisy, so absolute expansion rates drift between runs;
the ratio of two searches timed side by side drifts much less. The C++ reference
(``benchmarks/cpp/astar_ref.cpp``) implements the same algorithm as the numba
kernel (move rule, octile heuristic, tie-breaking toward larger g, heap with lazy
deletion, padded grid, generation stamps), so both expand the same nodes and the
ratio compares implementation speed only. Measured on these machines, a careful
numba A* takes 0.8-1.0x the C++ time per query; this asserts <= 1.25x.

Each timed round runs one C++ pass and one numba pass over all 10000 Simple.3dmap
scenarios, alternating which goes first; the ratio is best numba pass / best C++
pass (the best pass is the one least disturbed by other load). The numba side is
timed through ``AStar.search`` (the kernel plus the per-query Python wrapper and
the path trace-back); the C++ side also traces every path back. The numba kernel
is compiled / loaded from cache before timing; the C++ compile is outside timing.
"""

from __future__ import annotations

import re
import shutil
import statistics
import subprocess
import time
from pathlib import Path

import pytest

from uavfire.io.movingai import read_benchmark
from uavfire.planners.astar import AStar

CPP_SOURCE = Path(__file__).resolve().parent / "cpp" / "astar_ref.cpp"
CXX_FLAGS = ["-O2", "-march=native", "-std=c++17"]
MAX_RATIO = 1.25
ROUNDS = 3
COST_TOL = 1e-3
_LINE = re.compile(r"scenarios=(\d+) expansions=(\d+) seconds=([0-9.eE+-]+) mismatches=(\d+)")


@pytest.fixture(scope="module")
def astar_ref_bin(tmp_path_factory) -> Path:
    cxx = shutil.which("g++")
    if cxx is None:
        pytest.fail("g++ not found on PATH: the C++ reference A* (benchmarks/cpp/astar_ref.cpp) cannot be built; "
                    "install g++ (e.g. apt-get install g++) to run this benchmark")
    out = tmp_path_factory.mktemp("astar_ref") / "astar_ref"
    proc = subprocess.run([cxx, *CXX_FLAGS, "-o", str(out), str(CPP_SOURCE)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.fail(f"compiling {CPP_SOURCE} failed (g++ {' '.join(CXX_FLAGS)}):\n{proc.stderr}")
    return out


def run_cpp(binary: Path, map_path: Path, scen_path: Path, repeat: int = 1) -> dict:
    proc = subprocess.run([str(binary), str(map_path), str(scen_path), str(repeat)],
                          capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        pytest.fail(f"astar_ref exited with {proc.returncode}:\n{proc.stderr}")
    m = _LINE.search(proc.stdout)
    if m is None:
        pytest.fail(f"unexpected astar_ref output: {proc.stdout!r}")
    n, exp, sec, mis = m.groups()
    return {"scenarios": int(n), "expansions": int(exp), "seconds": float(sec), "mismatches": int(mis)}


def test_astar_vs_cpp_ratio(benchmark, movingai_dir, astar_ref_bin):
    map_path = movingai_dir / "Simple.3dmap"
    scen_path = movingai_dir / "Simple.3dmap.3dscen"
    grid, scen = read_benchmark(map_path, scen_path)
    planner = AStar()
    planner.search(grid, scen[0].start, scen[0].goal)  # compile / load from cache, touch the buffers

    def numba_pass() -> dict:
        total = 0
        mismatches = 0
        t0 = time.perf_counter()
        for s in scen:
            _code, exp, cost, _path = planner.search(grid, s.start, s.goal)
            total += exp
            mismatches += not abs(cost - s.optimal) <= COST_TOL
        seconds = time.perf_counter() - t0
        return {"expansions": total, "seconds": seconds, "mismatches": mismatches}

    cpp_runs: list[dict] = []
    numba_runs: list[dict] = []

    def one_round():
        # alternate the order so neither side always runs first after a pause
        if len(cpp_runs) % 2 == 0:
            cpp_runs.append(run_cpp(astar_ref_bin, map_path, scen_path))
            numba_runs.append(numba_pass())
        else:
            numba_runs.append(numba_pass())
            cpp_runs.append(run_cpp(astar_ref_bin, map_path, scen_path))

    benchmark.pedantic(one_round, rounds=ROUNDS, iterations=1, warmup_rounds=0)

    cpp_best = min(r["seconds"] for r in cpp_runs)
    numba_best = min(r["seconds"] for r in numba_runs)
    cpp_exp = cpp_runs[0]["expansions"]
    numba_exp = numba_runs[0]["expansions"]
    ratio = numba_best / cpp_best
    paired = [n["seconds"] / c["seconds"] for n, c in zip(numba_runs, cpp_runs)]
    info = {
        "scenarios": len(scen),
        "cpp_expansions": cpp_exp,
        "numba_expansions": numba_exp,
        "cpp_expansions_per_s": cpp_exp / cpp_best,
        "numba_expansions_per_s": numba_exp / numba_best,
        "cpp_best_s": cpp_best,
        "numba_best_s": numba_best,
        "cpp_s_all": [r["seconds"] for r in cpp_runs],
        "numba_s_all": [r["seconds"] for r in numba_runs],
        "ratio_numba_over_cpp": ratio,
        "ratio_paired_median": statistics.median(paired),
        "cpp_mismatches": cpp_runs[0]["mismatches"],
        "numba_mismatches": numba_runs[0]["mismatches"],
    }
    benchmark.extra_info.update(info)
    print(
        f"\nA* on Simple.3dmap, {len(scen)} scenarios, best of {ROUNDS} interleaved passes:"
        f"\n  C++   {cpp_exp / cpp_best / 1e6:.2f} M expansions/s  ({cpp_best:.3f} s, {cpp_exp} expansions)"
        f"\n  numba {numba_exp / numba_best / 1e6:.2f} M expansions/s  ({numba_best:.3f} s, {numba_exp} expansions)"
        f"\n  ratio numba/C++ time {ratio:.3f} (paired per-round median {statistics.median(paired):.3f}; "
        f"limit {MAX_RATIO})"
    )

    assert all(r["scenarios"] == len(scen) for r in cpp_runs), "C++ reference read a different number of scenarios"
    assert all(r["mismatches"] == 0 for r in cpp_runs), f"C++ reference: {cpp_runs[0]['mismatches']} non-optimal costs"
    assert all(r["mismatches"] == 0 for r in numba_runs), f"numba A*: {numba_runs[0]['mismatches']} non-optimal costs"
    # same algorithm and tie-breaking: the counts must agree, else the ratio compares different work
    assert abs(cpp_exp - numba_exp) <= 0.01 * numba_exp, (
        f"expansion counts differ: C++ {cpp_exp}, numba {numba_exp}; the two searches no longer do the same work")
    assert ratio <= MAX_RATIO, f"numba A* takes {ratio:.2f}x the C++ reference's time (limit {MAX_RATIO}x)"
