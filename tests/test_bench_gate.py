"""The performance gate's verdicts (benchmarks/gate.py): fabricated pytest-benchmark JSON in, verdict out.

No benchmark runs here: each run is a dict shaped like pytest-benchmark's
``--benchmark-json`` output with the calibration samples that benchmarks/conftest.py
adds, so every branch of the verdict is exercised with known numbers.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

GATE_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "gate.py"
_spec = importlib.util.spec_from_file_location("bench_gate", GATE_PATH)
gate = importlib.util.module_from_spec(_spec)
sys.modules["bench_gate"] = gate  # dataclasses look their module up while the class is built
_spec.loader.exec_module(gate)

LOOP_S = 0.080
REDUCE_S = 0.016
CAL_REF_S = (LOOP_S * REDUCE_S) ** 0.5  # the geometric mean the gate divides by


def bench(name: str, median_s: float, loop_s=None, reduce_s=None, timer: str = "process_time", data=None) -> dict:
    """One benchmark entry; calibration samples in time order (6: as given or steady); round times
    ``data`` (5 rounds of ``median_s`` unless given)."""
    loop_s = loop_s if loop_s is not None else [LOOP_S] * 6
    reduce_s = reduce_s if reduce_s is not None else [REDUCE_S] * 6
    return {
        "group": None, "name": name.split("::")[-1], "fullname": name, "params": None, "param": None,
        "extra_info": {"calibration_s": {"numba_loop": list(loop_s), "numpy_reduction": list(reduce_s)}},
        "options": {"disable_gc": False, "timer": timer, "min_rounds": 5, "max_time": 1.0, "min_time": 5e-06,
                    "precision": None, "confidence": None, "warmup": False},
        "stats": {"min": median_s * 0.95, "max": median_s * 1.1, "mean": median_s, "stddev": 0.0, "rounds": 5,
                  "median": median_s, "iqr": 0.0, "q1": median_s, "q3": median_s, "iqr_outliers": 0,
                  "stddev_outliers": 0, "outliers": "0;0", "ld15iqr": median_s, "hd15iqr": median_s,
                  "ops": 1 / median_s, "total": 5 * median_s, "iterations": 1,
                  "data": list(data) if data is not None else [median_s] * 5},
    }


def run(*benches) -> dict:
    return {"machine_info": {}, "commit_info": {}, "benchmarks": list(benches),
            "datetime": "2026-12-15T21:00:00", "version": "5.3.1"}


NAMES = ["benchmarks/bench_hot_paths.py::test_a", "benchmarks/bench_hot_paths.py::test_b[x]"]


@pytest.fixture
def baseline():
    return gate.make_baseline([run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.50))])


def test_baseline_holds_ratio_over_the_calibration_geometric_mean(baseline):
    assert baseline["format"] == gate.FORMAT
    assert set(baseline["benchmarks"]) == set(NAMES)
    assert baseline["benchmarks"][NAMES[0]]["ratio"] == pytest.approx(0.10 / CAL_REF_S)
    assert baseline["benchmarks"][NAMES[1]]["ratio"] == pytest.approx(0.50 / CAL_REF_S)


def test_baseline_of_several_runs_keeps_the_median_ratio():
    runs = [run(bench(NAMES[0], m)) for m in (0.10, 0.30, 0.11)]
    b = gate.make_baseline(runs)
    assert b["runs"] == 3
    assert b["benchmarks"][NAMES[0]]["ratio"] == pytest.approx(0.11 / CAL_REF_S)


def test_unchanged_run_passes(baseline):
    v = gate.compare(run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.50)), baseline)
    assert v.code == gate.PASS, v.text
    assert "pass: 2 benchmarks" in v.text


def test_growth_within_tolerance_passes_and_beyond_fails(baseline):
    ok = gate.compare(run(bench(NAMES[0], 0.10 * 1.24), bench(NAMES[1], 0.50)), baseline)
    assert ok.code == gate.PASS, ok.text
    bad = gate.compare(run(bench(NAMES[0], 0.10 * 1.26), bench(NAMES[1], 0.50)), baseline)
    assert bad.code == gate.REGRESSION
    assert "REGRESSION" in bad.text and NAMES[0] in bad.text and NAMES[1] not in bad.text.split("REGRESSION")[1]


def test_a_uniformly_slower_machine_is_not_a_regression(baseline):
    """Everything (benchmarks and calibration) 2x slower: the ratios, hence the verdict, are unchanged."""
    slow = run(bench(NAMES[0], 0.20, [2 * LOOP_S] * 6, [2 * REDUCE_S] * 6),
               bench(NAMES[1], 1.00, [2 * LOOP_S] * 6, [2 * REDUCE_S] * 6))
    v = gate.compare(slow, baseline)
    assert v.code == gate.PASS, v.text


def test_a_slower_benchmark_on_a_faster_machine_is_still_caught(baseline):
    """Calibration 2x faster, benchmark unchanged in seconds: its ratio doubled."""
    v = gate.compare(run(bench(NAMES[0], 0.10, [LOOP_S / 2] * 6, [REDUCE_S / 2] * 6),
                         bench(NAMES[1], 0.25, [LOOP_S / 2] * 6, [REDUCE_S / 2] * 6)), baseline)
    assert v.code == gate.REGRESSION
    assert NAMES[0].removeprefix("benchmarks/") in v.text


def test_faster_beyond_tolerance_passes_with_a_hint(baseline):
    v = gate.compare(run(bench(NAMES[0], 0.05), bench(NAMES[1], 0.50)), baseline)
    assert v.code == gate.PASS
    assert "got faster" in v.text and "make bench-baseline" in v.text


def test_no_baseline_says_how_to_create_one():
    v = gate.compare(run(bench(NAMES[0], 0.10)), None)
    assert v.code == gate.BAD_INPUT
    assert "make bench-baseline" in v.text


def test_different_benchmark_set_names_missing_and_extra(baseline):
    other = "benchmarks/bench_hot_paths.py::test_weighted_astar"
    v = gate.compare(run(bench(NAMES[0], 0.10), bench(other, 0.2)), baseline)
    assert v.code == gate.BAD_INPUT
    missing = [ln for ln in v.lines if "missing" in ln]
    extra = [ln for ln in v.lines if "extra" in ln]
    assert len(missing) == 1 and NAMES[1] in missing[0]
    assert len(extra) == 1 and other in extra[0]
    assert "make bench-baseline" in v.text


def test_scattered_calibration_is_an_unstable_machine_not_a_regression(baseline):
    """Calibration repeats that scatter beyond the bound: exit 3 with that message, even
    though the benchmark itself also looks 3x slower."""
    noisy = [LOOP_S * f for f in (1.0, 1.6, 0.7, 1.3, 0.6, 1.9)]
    v = gate.compare(run(bench(NAMES[0], 0.30, loop_s=noisy), bench(NAMES[1], 0.50, loop_s=noisy)), baseline)
    assert v.code == gate.UNSTABLE
    assert "unstable machine" in v.text and "numba_loop" in v.text
    assert "REGRESSION" not in v.text


def test_load_change_during_one_benchmark_is_an_unstable_machine(baseline):
    """Steady repeats, but the load changed between the before and after brackets of one benchmark."""
    shifted = [LOOP_S] * 3 + [LOOP_S * 1.8] * 3
    v = gate.compare(run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.50, loop_s=shifted)), baseline)
    assert v.code == gate.UNSTABLE
    assert NAMES[1] in v.text and "while" in v.text


def test_calibration_noise_within_bounds_is_stable(baseline):
    jitter = [LOOP_S * f for f in (1.0, 1.05, 0.97, 1.02, 0.99, 1.08)]
    v = gate.compare(run(bench(NAMES[0], 0.10, loop_s=jitter), bench(NAMES[1], 0.50, loop_s=jitter)), baseline)
    assert v.code == gate.PASS, v.text


def test_unstable_runs_do_not_become_a_baseline():
    noisy = [LOOP_S * f for f in (1.0, 1.6, 0.7, 1.3, 0.6, 1.9)]
    with pytest.raises(gate.GateInputError, match="unstable"):
        gate.make_baseline([run(bench(NAMES[0], 0.1, loop_s=noisy))])


def test_runs_of_different_sets_do_not_become_a_baseline():
    with pytest.raises(gate.GateInputError, match="different benchmark set"):
        gate.make_baseline([run(bench(NAMES[0], 0.1)), run(bench(NAMES[1], 0.1))])


def test_run_without_calibration_or_with_another_timer_is_bad_input(baseline):
    b = bench(NAMES[0], 0.10)
    del b["extra_info"]["calibration_s"]
    v = gate.compare(run(b, bench(NAMES[1], 0.5)), baseline)
    assert v.code == gate.BAD_INPUT and "calibration" in v.text
    v = gate.compare(run(bench(NAMES[0], 0.1, timer="perf_counter"), bench(NAMES[1], 0.5, timer="perf_counter")),
                     baseline)
    assert v.code == gate.BAD_INPUT and "perf_counter" in v.text
    assert gate.compare({"benchmarks": []}, baseline).code == gate.BAD_INPUT


def test_cli_compare_exit_codes(tmp_path, baseline):
    """The command line: a missing baseline exits non-zero before anything runs, saying how to
    record one; ``compare`` exits with the verdict's code."""
    run_path = tmp_path / "run.json"
    run_path.write_text(json.dumps(run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.50))))
    missing = subprocess.run([sys.executable, str(GATE_PATH), "compare", str(run_path), "--baseline",
                              str(tmp_path / "none.json")], capture_output=True, text=True)
    assert missing.returncode == gate.BAD_INPUT
    assert "no baseline" in missing.stderr and "make bench-baseline" in missing.stderr
    base_path = tmp_path / "baseline.json"
    base_path.write_text(json.dumps(baseline))
    ok = subprocess.run([sys.executable, str(GATE_PATH), "compare", str(run_path), "--baseline", str(base_path)],
                        capture_output=True, text=True)
    assert ok.returncode == gate.PASS, ok.stderr
    run_path.write_text(json.dumps(run(bench(NAMES[0], 0.20), bench(NAMES[1], 0.50))))
    slow = subprocess.run([sys.executable, str(GATE_PATH), "compare", str(run_path), "--baseline", str(base_path)],
                          capture_output=True, text=True)
    assert slow.returncode == gate.REGRESSION and "REGRESSION" in slow.stderr


def test_cli_baseline_from_saved_runs(tmp_path):
    """``baseline --from`` records from saved runs; an unstable run writes nothing and exits 3."""
    good = tmp_path / "good.json"
    good.write_text(json.dumps(run(bench(NAMES[0], 0.10))))
    out = tmp_path / "baseline.json"
    ok = subprocess.run([sys.executable, str(GATE_PATH), "baseline", "--from", str(good), "--baseline", str(out)],
                        capture_output=True, text=True)
    assert ok.returncode == gate.PASS, ok.stderr
    assert json.loads(out.read_text())["benchmarks"][NAMES[0]]["ratio"] == pytest.approx(0.10 / CAL_REF_S)
    noisy = tmp_path / "noisy.json"
    noisy.write_text(json.dumps(run(bench(NAMES[0], 0.1, loop_s=[LOOP_S * f for f in (1.0, 1.6, 0.7, 1.3, 0.6, 1.9)]))))
    out2 = tmp_path / "baseline2.json"
    bad = subprocess.run([sys.executable, str(GATE_PATH), "baseline", "--from", str(noisy), "--baseline", str(out2)],
                         capture_output=True, text=True)
    assert bad.returncode == gate.UNSTABLE and "unstable" in bad.stderr
    assert not out2.exists()


def test_the_ratio_uses_lower_quartiles_so_slow_rounds_or_samples_do_not_move_it(baseline):
    """CPU-time noise only adds time: rounds (here 3 of 5, so the median moves) or a calibration
    sample hit by another job are ignored."""
    spiky_rounds = [0.10, 0.30, 0.35, 0.10, 0.32]
    spiky_cal = [LOOP_S] * 5 + [3 * LOOP_S] + [LOOP_S] * 6
    r = gate.ratios(run(bench(NAMES[0], 0.10, data=spiky_rounds, loop_s=spiky_cal, reduce_s=[REDUCE_S] * 12)))
    assert r[NAMES[0]]["ratio"] == pytest.approx(0.10 / CAL_REF_S)
    assert gate.unstable_benchmarks(run(bench(NAMES[0], 0.1, loop_s=spiky_cal, reduce_s=[REDUCE_S] * 12))) == {}


def test_a_regression_is_reported_though_another_benchmarks_calibration_scattered(baseline):
    """One benchmark 2.4x slower on a stable calibration, another measured while the machine
    scattered: a regression naming the first (an unstable neighbour must not hide it), the
    second without a verdict; with the first unchanged, the run has no verdict at all."""
    noisy = [LOOP_S * f for f in (1.0, 1.6, 0.7, 1.3, 0.6, 1.9)]
    v = gate.compare(run(bench(NAMES[0], 0.24), bench(NAMES[1], 0.50, loop_s=noisy)), baseline)
    assert v.code == gate.REGRESSION, v.text
    assert NAMES[0] in v.text.split("REGRESSION")[1] and NAMES[1] not in v.text.split("REGRESSION")[1]
    assert "no verdict (calibration unstable)" in v.text
    quiet = gate.compare(run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.50, loop_s=noisy)), baseline)
    assert quiet.code == gate.UNSTABLE and "REGRESSION" not in quiet.text


def test_unstable_benchmarks_names_only_the_benchmark_whose_own_calibration_scattered():
    noisy = [LOOP_S * f for f in (1.0, 1.6, 0.7, 1.3, 0.6, 1.9)]
    bad = gate.unstable_benchmarks(run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.50, loop_s=noisy)))
    assert list(bad) == [NAMES[1]]
    assert "numba_loop" in bad[NAMES[1]][0] and "scattered" in bad[NAMES[1]][0]


def test_a_remeasured_benchmark_replaces_its_unstable_measurement(baseline):
    """What ``check`` does with an unstable bracket: measure that benchmark again and judge the new one."""
    noisy = [LOOP_S * f for f in (1.0, 1.6, 0.7, 1.3, 0.6, 1.9)]
    first = run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.90, loop_s=noisy))
    assert gate.compare(first, baseline).code == gate.UNSTABLE
    merged = gate.merge(first, run(bench(NAMES[1], 0.50)))
    assert gate.run_measurement(merged, NAMES[1]) == 2 and gate.run_measurement(merged, NAMES[0]) == 1
    v = gate.compare(merged, baseline)
    assert v.code == gate.PASS, v.text
    # still unstable after the re-measurement: still no verdict
    assert gate.compare(gate.merge(first, run(bench(NAMES[1], 0.90, loop_s=noisy))), baseline).code == gate.UNSTABLE


def test_a_regression_must_show_in_the_confirming_measurement(baseline):
    slow = run(bench(NAMES[0], 0.10 * 1.4), bench(NAMES[1], 0.50))
    assert gate.compare(slow, baseline).code == gate.REGRESSION
    not_again = gate.compare(slow, baseline, confirm=run(bench(NAMES[0], 0.10 * 1.1)))
    assert not_again.code == gate.PASS, not_again.text
    assert "not confirmed" in not_again.text
    again = gate.compare(slow, baseline, confirm=run(bench(NAMES[0], 0.10 * 1.5)))
    assert again.code == gate.REGRESSION
    assert "again +50.0%" in again.text and NAMES[0] in again.text.split("REGRESSION")[1]
    noisy = [LOOP_S * f for f in (1.0, 1.6, 0.7, 1.3, 0.6, 1.9)]
    unsure = gate.compare(slow, baseline, confirm=run(bench(NAMES[0], 0.10 * 1.5, loop_s=noisy)))
    assert unsure.code == gate.UNSTABLE and "REGRESSION" not in unsure.text


def test_a_regression_must_show_in_every_confirmation(baseline):
    """``check`` confirms twice, each confirmation replacing the last one's measurements
    (``merge``): a benchmark is a regression only while it grew in the run and in the latest."""
    slow = run(bench(NAMES[0], 0.14), bench(NAMES[1], 0.70))
    c1 = run(bench(NAMES[0], 0.15), bench(NAMES[1], 0.75))
    v1 = gate.compare(slow, baseline, confirm=c1)
    assert v1.code == gate.REGRESSION and v1.slower == sorted(NAMES)
    c2 = gate.merge(c1, run(bench(NAMES[0], 0.105)))  # the second confirmation of NAMES[0] does not grow
    v2 = gate.compare(slow, baseline, confirm=c2)
    assert v2.code == gate.REGRESSION and v2.slower == [NAMES[1]], v2.text
    assert "not confirmed" in v2.text


def test_a_baseline_of_the_old_format_is_refused(baseline):
    old = {**baseline, "format": "uavfire-bench-gate 1"}
    v = gate.compare(run(bench(NAMES[0], 0.10), bench(NAMES[1], 0.50)), old)
    assert v.code == gate.BAD_INPUT and "make bench-baseline" in v.text


# -- a memory-bound benchmark's own bound ----------------------------------------------

LARGE = "benchmarks/bench_large_grids.py::test_astar_large_city"


def memory_bound(b: dict) -> dict:
    b["extra_info"]["memory_bound"] = True
    return b


@pytest.fixture
def memory_baseline():
    return gate.make_baseline([run(bench(NAMES[0], 0.10), memory_bound(bench(LARGE, 1.0)))])


def test_the_baseline_flags_the_memory_bound_benchmarks(memory_baseline):
    assert memory_baseline["benchmarks"][LARGE]["memory_bound"] is True
    assert "memory_bound" not in memory_baseline["benchmarks"][NAMES[0]]


def test_a_memory_bound_benchmark_is_held_to_its_own_wider_bound(memory_baseline):
    # +100 %: within the range an unchanged tree showed (ratio 29-65), not a regression
    v = gate.compare(run(bench(NAMES[0], 0.10), memory_bound(bench(LARGE, 2.0))), memory_baseline)
    assert v.code == gate.PASS, v.text
    assert "memory-bound: bound +150 %" in v.text
    # a kernel made 3x slower is caught
    v = gate.compare(run(bench(NAMES[0], 0.10), memory_bound(bench(LARGE, 3.0))), memory_baseline)
    assert v.code == gate.REGRESSION and v.slower == [LARGE], v.text
    # ... and the other benchmarks keep the 25 % bound
    v = gate.compare(run(bench(NAMES[0], 0.13), memory_bound(bench(LARGE, 1.0))), memory_baseline)
    assert v.code == gate.REGRESSION and v.slower == [NAMES[0]], v.text
    # the bound is an option
    v = gate.compare(run(bench(NAMES[0], 0.10), memory_bound(bench(LARGE, 2.0))), memory_baseline,
                     memory_tolerance=0.5)
    assert v.code == gate.REGRESSION and v.slower == [LARGE], v.text


def test_the_baselines_flag_holds_when_a_run_lacks_it(memory_baseline):
    # a run made without the marker (an edited benchmark) is still judged as memory-bound by the baseline
    v = gate.compare(run(bench(NAMES[0], 0.10), bench(LARGE, 2.0)), memory_baseline)
    assert v.code == gate.PASS, v.text


def test_cli_rejects_a_bad_memory_tolerance(tmp_path, memory_baseline):
    base = tmp_path / "baseline.json"
    base.write_text(json.dumps(memory_baseline))
    r = subprocess.run([sys.executable, str(GATE_PATH), "compare", str(base), "--baseline", str(base),
                        "--memory-tolerance", "-1"], capture_output=True, text=True)
    assert r.returncode == gate.BAD_INPUT and "--memory-tolerance" in r.stderr


def test_a_memory_bound_benchmark_is_called_faster_only_beyond_its_bound(memory_baseline):
    v = gate.compare(run(bench(NAMES[0], 0.10), memory_bound(bench(LARGE, 0.5))), memory_baseline)
    assert v.code == gate.PASS and "got faster" not in v.text, v.text  # within its noise
    v = gate.compare(run(bench(NAMES[0], 0.10), memory_bound(bench(LARGE, 0.3))), memory_baseline)
    assert v.code == gate.PASS and "got faster" in v.text and LARGE in v.text, v.text
    assert "60 % if memory-bound" in v.text
