"""Exact A* against a tight C++ A* measured in the same run: a ratio, not an absolute rate.

The machine is shared and noisy, so absolute expansion rates drift between runs;
the ratio of two searches timed side by side drifts much less. The C++ reference
(``benchmarks/cpp/astar_ref.cpp``) implements the same algorithm as the numba
kernel (move rule, octile heuristic, tie-breaking toward larger g, heap with lazy
deletion and the same sift steps, padded grid, generation stamps), so both expand
exactly the same nodes (asserted: equal expansion counts) and the ratio compares
implementation speed only.

Two inputs, the same queries on both sides:

- all 10 000 scenarios of MovingAI's Simple.3dmap (1.4 M voxels: the search state
  fits in the L3 cache; the per-query Python wrapper counts);
- the 50.3 M-voxel generated map of ``bench_large_grids.py`` (written in the
  MovingAI format into a temporary directory, 6 long queries: memory traffic per
  expansion decides);
- the ``large`` city's planning grid (100.8 M voxels, 10.8 M blocked), written the same way
  with 6 long queries by the MovingAI (grid26) rule, the rule the C++ side implements (the
  city's missions fly the pitch-limited lattice, which the C++ side does not have).

Each round runs one C++ pass and one numba pass over all queries of a map,
alternating which goes first. Both sides are timed with CPU time (the C++ binary
reports its own process CPU time of the solving loop; numba ``time.process_time``
around the loop): on a shared machine wall time also counts the waits for a core.
The quoted ratio is the median over rounds of numba / C++ in the same round. The
numba side is timed through ``AStar.search`` (the kernel plus the per-query Python
wrapper and the path trace-back); the C++ side also traces every path back. The
numba kernel is compiled / loaded from cache before timing; the C++ compile is
outside timing. The limits are regression guards with room for the noise of a
loaded machine; the measured ratios are in docs/benchmarks.md.
"""

from __future__ import annotations

import re
import shutil
import statistics
import subprocess
import time
from pathlib import Path

import pytest

from bench_large_grids import write_city_map, write_generated_map
from uavfire.io.movingai import read_benchmark
from uavfire.planners.astar import AStar

CPP_SOURCE = Path(__file__).resolve().parent / "cpp" / "astar_ref.cpp"
CXX_FLAGS = ["-O2", "-march=native", "-std=c++17"]
#: numba / C++ CPU time, median over rounds (measured: about 0.95-1.0 and 0.8-0.85)
MAX_RATIO_SIMPLE = 1.10
MAX_RATIO_LARGE = 1.0
COST_TOL = 1e-3
_LINE = re.compile(r"scenarios=(\d+) expansions=(\d+) seconds=([0-9.eE+-]+) mismatches=(\d+) "
                   r"cpu_seconds=([0-9.eE+-]+)")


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
    n, exp, _wall, mis, cpu = m.groups()
    return {"scenarios": int(n), "expansions": int(exp), "seconds": float(cpu), "mismatches": int(mis)}


def compare(benchmark, binary, map_path, scen_path, rounds: int, max_ratio: float, label: str):
    """Interleaved C++ / numba passes over every query of a map; asserts equal work and the ratio."""
    grid, scen = read_benchmark(map_path, scen_path)
    planner = AStar()
    planner.search(grid, scen[0].start, scen[0].goal)  # compile / load from cache, touch the buffers

    def numba_pass() -> dict:
        total = 0
        mismatches = 0
        t0 = time.process_time()
        for s in scen:
            _code, exp, cost, _path = planner.search(grid, s.start, s.goal)
            total += exp
            mismatches += not abs(cost - s.optimal) <= COST_TOL
        seconds = time.process_time() - t0
        return {"expansions": total, "seconds": seconds, "mismatches": mismatches}

    cpp_runs: list[dict] = []
    numba_runs: list[dict] = []

    def one_round():
        # alternate the order so neither side always runs first after a pause
        if len(cpp_runs) % 2 == 0:
            cpp_runs.append(run_cpp(binary, map_path, scen_path))
            numba_runs.append(numba_pass())
        else:
            numba_runs.append(numba_pass())
            cpp_runs.append(run_cpp(binary, map_path, scen_path))

    benchmark.pedantic(one_round, rounds=rounds, iterations=1, warmup_rounds=0)

    paired = [n["seconds"] / c["seconds"] for n, c in zip(numba_runs, cpp_runs)]
    ratio = statistics.median(paired)
    cpp_exp = cpp_runs[0]["expansions"]
    numba_exp = numba_runs[0]["expansions"]
    cpp_med = statistics.median(r["seconds"] for r in cpp_runs)
    numba_med = statistics.median(r["seconds"] for r in numba_runs)
    benchmark.extra_info.update({
        "voxels": int(grid.occ.size),
        "scenarios": len(scen),
        "cpp_expansions": cpp_exp,
        "numba_expansions": numba_exp,
        "cpp_cpu_s_all": [r["seconds"] for r in cpp_runs],
        "numba_cpu_s_all": [r["seconds"] for r in numba_runs],
        "ratio_paired_all": paired,
        "ratio_numba_over_cpp": ratio,
        "cpp_us_per_query": cpp_med / len(scen) * 1e6,
        "numba_us_per_query": numba_med / len(scen) * 1e6,
    })
    print(
        f"\nA* on {label}, {len(scen)} queries, {rounds} interleaved rounds (CPU time, medians):"
        f"\n  C++   {cpp_med / len(scen) * 1e6:.0f} us/query  ({cpp_exp / cpp_med / 1e6:.2f} M expansions/s)"
        f"\n  numba {numba_med / len(scen) * 1e6:.0f} us/query  ({numba_exp / numba_med / 1e6:.2f} M expansions/s)"
        f"\n  ratio numba/C++ {ratio:.3f} (per round {', '.join(f'{x:.3f}' for x in paired)}; limit {max_ratio})"
    )

    assert all(r["scenarios"] == len(scen) for r in cpp_runs), "C++ reference read a different number of scenarios"
    assert all(r["mismatches"] == 0 for r in cpp_runs), f"C++ reference: {cpp_runs[0]['mismatches']} non-optimal costs"
    assert all(r["mismatches"] == 0 for r in numba_runs), f"numba A*: {numba_runs[0]['mismatches']} non-optimal costs"
    # same algorithm and tie-breaking: the counts must be identical, else the ratio compares different work
    assert all(r["expansions"] == cpp_exp for r in cpp_runs + numba_runs), (
        f"expansion counts differ: C++ {cpp_exp}, numba {numba_exp}; the two searches no longer do the same work")
    assert ratio <= max_ratio, f"numba A* takes {ratio:.2f}x the C++ reference's CPU time (limit {max_ratio}x)"


def test_astar_vs_cpp_ratio(benchmark, movingai_dir, astar_ref_bin):
    compare(benchmark, astar_ref_bin, movingai_dir / "Simple.3dmap", movingai_dir / "Simple.3dmap.3dscen",
            rounds=5, max_ratio=MAX_RATIO_SIMPLE, label="Simple.3dmap")


def test_astar_vs_cpp_ratio_50m_voxels(benchmark, astar_ref_bin, tmp_path_factory):
    map_path, scen_path = write_generated_map(tmp_path_factory.mktemp("movingai_large"), AStar())
    compare(benchmark, astar_ref_bin, map_path, scen_path, rounds=3, max_ratio=MAX_RATIO_LARGE,
            label="the generated 50.3 M-voxel map")


def test_astar_vs_cpp_ratio_large_city(benchmark, astar_ref_bin, tmp_path_factory):
    map_path, scen_path = write_city_map(tmp_path_factory.mktemp("movingai_city"), AStar())
    compare(benchmark, astar_ref_bin, map_path, scen_path, rounds=3, max_ratio=MAX_RATIO_LARGE,
            label="the large city's 100.8 M-voxel planning grid")
