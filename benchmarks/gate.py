"""The CI performance gate: benchmark medians over a calibration, against a committed baseline.

Usage (the Makefile's ``bench-check`` and ``bench-baseline`` call these)::

    python benchmarks/gate.py check               # run the gate suite, compare with the baseline
    python benchmarks/gate.py baseline [--runs 3] # run it --runs times, write the baseline
    python benchmarks/gate.py baseline --from RUN.json ...  # the baseline of saved gate runs
    python benchmarks/gate.py compare RUN.json [--confirm RUN2.json]  # judge saved pytest-benchmark JSON

The gate suite is every benchmark marked ``gate`` (``bench_hot_paths.py`` and the
``large`` city in ``bench_large_grids.py``), run with ``--benchmark-timer
time.process_time`` (CPU time: a process that waits for a core while other jobs
run is not charged for the wait). ``benchmarks/conftest.py`` samples the
calibration workloads (``calibration.py``) right before each benchmark, before
every one of its rounds and right after it, timed the same way.

For each benchmark, ``ratio = time / calibration``: ``time`` is the lower quartile
of its rounds, ``calibration`` the geometric mean over the workloads of the lower
quartile of that benchmark's own samples (CPU-time noise only adds time). The
verdict, in this order:

- **bad input** (exit 2): no baseline (the message says how to record one), a
  baseline of a different benchmark set (the missing and extra benchmarks are
  named), another format or timer, a run without calibration samples;
- **regression** (exit 1): the ratio of a benchmark whose own calibration was
  stable grew by more than ``--tolerance`` (25 %; ``--memory-tolerance``, 150 %, for
  a memory-bound benchmark, below) over the baseline's, and again
  in each of ``CONFIRMATIONS`` (2) further (stable) measurements of the benchmarks
  that grew (``check`` makes them; ``--no-confirm`` skips them), whatever the
  other benchmarks' calibration did;
- **unstable machine** (exit 3), never reported as a regression: no benchmark
  regressed, but some benchmark's own calibration samples scatter by more than
  ``--max-spread`` (interquartile range over lower quartile) or drift by more
  than ``--max-drift`` (first half against second half: the load changed while
  it ran), even after that benchmark was measured again ``--retries`` times, so
  that benchmark has no verdict;
- **suite failed** (exit 4): a benchmark errored or its own assertion failed;
- **pass** (exit 0), with improvements over the tolerance listed (a hint to
  re-record the baseline).

A **memory-bound** benchmark (marked ``memory_bound``: exact A* on the 101 M-voxel
``large`` city, whose searches touch about 30 MB of 4 KB pages spread through
846 MB arrays) has its own, wider tolerance. On an unchanged tree and an idle
machine its ratio ranged from 29 to 65 between processes (its time 0.96-3.3 s for
the same 1,162,791 expansions) while every calibration workload stayed within
about 30 %, and no workload tried tracked it (docs/benchmarks.md, "The
memory-bound benchmark"): a 25 % bound on it fails CI on noise, a 150 % bound still
catches a kernel made several times slower.

docs/benchmarks.md says when and how to re-record the baseline.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BASELINE = HERE / "baseline.json"
#: Where the last gate run's pytest-benchmark JSON is kept for inspection (git-ignored, ``make clean``).
LAST_RUN_DIR = ROOT / ".benchmarks" / "gate"
#: 2: lower quartiles instead of medians, interleaved calibration, the 128 MiB chase;
#: 3: memory-bound benchmarks flagged (an older baseline is refused)
FORMAT = "uavfire-bench-gate 3"
TIMER = "time.process_time"
#: A ratio may grow by this fraction before the gate fails.
TOLERANCE = 0.25
#: ... and a memory-bound benchmark's by this one (its ratio's range on an unchanged tree: 29-65).
MEMORY_TOLERANCE = 1.5
#: Largest interquartile range / lower quartile of one calibration workload over one benchmark's samples.
MAX_SPREAD = 0.25
#: Largest relative difference between the lower quartiles of the first and second half of those samples.
MAX_DRIFT = 0.25
#: Times a benchmark whose calibration was unstable is measured again before the run is called unstable.
RETRIES = 2
#: Further measurements a regression must show in (``check``; ``--no-confirm``: none).
CONFIRMATIONS = 2
BASELINE_RUNS = 3
#: Exit codes.
PASS, REGRESSION, BAD_INPUT, UNSTABLE, SUITE_FAILED = 0, 1, 2, 3, 4
RECORD_HINT = "record one on purpose with `make bench-baseline` and commit benchmarks/baseline.json"


class GateInputError(Exception):
    """A run or baseline the gate cannot compare (exit 2)."""


@dataclass
class Verdict:
    code: int
    lines: list = field(default_factory=list)
    #: the benchmarks a regression names
    slower: list = field(default_factory=list)

    @property
    def text(self) -> str:
        return "\n".join(self.lines)


# -- reading a pytest-benchmark JSON ------------------------------------------


def _median(xs) -> float:
    return float(statistics.median(xs))


def _quartiles(xs) -> tuple[float, float]:
    """Lower and upper quartile (inclusive method: a single sample is both)."""
    xs = [float(x) for x in xs]
    if len(xs) == 1:
        return xs[0], xs[0]
    q = statistics.quantiles(xs, n=4, method="inclusive")
    return q[0], q[2]


def lower_quartile(xs) -> float:
    """The statistic of both sides of a ratio: CPU-time noise only ever adds time (another
    job's cache and memory traffic, interrupts), so the lower quartile tracks the work
    done more closely than the median, and unlike the minimum it is not one lucky sample."""
    return _quartiles(xs)[0]


def bench_samples(b: dict) -> list[float]:
    """A benchmark's round times (pytest-benchmark's ``stats.data``; its ``q1`` if the data was not saved)."""
    data = b["stats"].get("data")
    return [float(x) for x in data] if data else [float(b["stats"]["q1"])]


def run_timer(run: dict) -> str:
    """The timer a run used (pytest-benchmark writes ``process_time`` or ``time.process_time``)."""
    timers = {str(b.get("options", {}).get("timer", "")).split(".")[-1] for b in run.get("benchmarks", [])}
    if len(timers) != 1:
        raise GateInputError(f"the run mixes timers {sorted(timers)}; run the gate suite through benchmarks/gate.py")
    return timers.pop()


def _check_benchmarks(run: dict) -> list:
    benches = run.get("benchmarks")
    if not isinstance(benches, list) or not benches:
        raise GateInputError("the run holds no benchmarks (is it a pytest-benchmark --benchmark-json file?)")
    for b in benches:
        if not b.get("extra_info", {}).get("calibration_s"):
            raise GateInputError(f"{b['fullname']} has no calibration samples (extra_info.calibration_s); "
                                 "run the benchmarks with benchmarks/conftest.py")
    return benches


def ratios(run: dict) -> dict[str, dict]:
    """Per benchmark (pytest-benchmark ``fullname``): its time, its calibration and their ratio.

    ``time_s`` is the lower quartile of the benchmark's rounds, ``calibration_s`` the
    geometric mean over the workloads of the lower quartile of that benchmark's own
    calibration samples (before, between and after its rounds).
    """
    out = {}
    for b in _check_benchmarks(run):
        per = {k: lower_quartile(v) for k, v in sorted(b["extra_info"]["calibration_s"].items())}
        ref = math.exp(sum(math.log(v) for v in per.values()) / len(per))
        t = lower_quartile(bench_samples(b))
        out[b["fullname"]] = {"time_s": t, "median_s": float(b["stats"]["median"]), "calibration_s": ref,
                              "ratio": t / ref, "memory_bound": bool(b["extra_info"].get("memory_bound", False))}
    return out


def unstable_benchmarks(run: dict, max_spread: float = MAX_SPREAD, max_drift: float = MAX_DRIFT) -> dict[str, list]:
    """Benchmarks whose own calibration cannot support a ratio, with the reasons (empty when all can).

    Per benchmark and workload, over the samples of its bracket (at least 4): the
    scatter, interquartile range over lower quartile, above ``max_spread``; or the
    drift, the lower quartiles of the first and second half of the samples (taken in
    time order) differing by more than ``max_drift`` (the load changed while it ran).
    """
    out: dict[str, list] = {}
    for b in _check_benchmarks(run):
        name = b["fullname"]
        for k, xs in sorted(b["extra_info"]["calibration_s"].items()):
            if len(xs) < 4:
                continue
            q1, q3 = _quartiles(xs)
            spread = (q3 - q1) / q1
            if spread > max_spread:
                out.setdefault(name, []).append(
                    f"calibration {k} scattered by {100 * spread:.0f} % while {name} ran (interquartile range over "
                    f"lower quartile of {len(xs)} samples, {1e3 * min(xs):.1f}-{1e3 * max(xs):.1f} ms; bound "
                    f"{100 * max_spread:.0f} %)")
            half = len(xs) // 2
            before, after = lower_quartile(xs[:half]), lower_quartile(xs[half:])
            drift = abs(after - before) / min(before, after)
            if drift > max_drift:
                out.setdefault(name, []).append(
                    f"calibration {k} changed by {100 * drift:.0f} % while {name} ran ({1e3 * before:.1f} ms in "
                    f"the first half, {1e3 * after:.1f} ms in the second; bound {100 * max_drift:.0f} %)")
    return out


def instability(run: dict, max_spread: float = MAX_SPREAD, max_drift: float = MAX_DRIFT) -> list[str]:
    """Why the run's calibration cannot support a verdict (empty when it can)."""
    return [m for ms in unstable_benchmarks(run, max_spread, max_drift).values() for m in ms]


def merge(run: dict, rerun: dict) -> dict:
    """``run`` with each benchmark that ``rerun`` measured again replaced by the new measurement."""
    new = {b["fullname"]: b for b in rerun.get("benchmarks", [])}
    out = dict(run)
    out["benchmarks"] = []
    for b in run["benchmarks"]:
        if b["fullname"] in new:
            b = dict(new[b["fullname"]])
            b["extra_info"] = {**b.get("extra_info", {}),
                               "gate_measurement": run_measurement(run, b["fullname"]) + 1}
        out["benchmarks"].append(b)
    return out


def run_measurement(run: dict, name: str) -> int:
    """How many times ``name`` was measured to get the entry in ``run`` (1 unless re-measured)."""
    for b in run.get("benchmarks", []):
        if b["fullname"] == name:
            return int(b.get("extra_info", {}).get("gate_measurement", 1))
    return 0


# -- the verdict ------------------------------------------------------------------


def compare(run: dict, baseline: dict | None, tolerance: float = TOLERANCE, max_spread: float = MAX_SPREAD,
            max_drift: float = MAX_DRIFT, confirm: dict | None = None,
            memory_tolerance: float = MEMORY_TOLERANCE) -> Verdict:
    """The gate's verdict on one run (pytest-benchmark JSON) against a baseline (see the module docstring).

    ``confirm``, if given, is a second measurement of (some of) the benchmarks: one
    that grew beyond the tolerance is a regression only if it grew beyond it in
    ``confirm`` too (a benchmark ``confirm`` does not hold cannot be confirmed, so it
    stays a regression); ``confirm``'s calibration must be stable as well. A
    benchmark flagged memory-bound (in the run or the baseline) is held to
    ``memory_tolerance`` instead of ``tolerance``.
    """
    if baseline is None:
        return Verdict(BAD_INPUT, [f"no baseline: {RECORD_HINT}"])
    try:
        if baseline.get("format") != FORMAT:
            raise GateInputError(f"the baseline's format is {baseline.get('format')!r}, expected {FORMAT!r}; "
                                 "re-record it with `make bench-baseline`")
        timer = run_timer(run)
        if timer != str(baseline["timer"]).split(".")[-1]:
            raise GateInputError(f"the run was timed with {timer}, the baseline with {baseline['timer']}; "
                                 "run the gate through benchmarks/gate.py")
        now = ratios(run)
        again = ratios(confirm) if confirm else {}
    except (GateInputError, KeyError, TypeError, ValueError) as exc:
        msg = str(exc) if isinstance(exc, GateInputError) else f"malformed run or baseline: {type(exc).__name__}: {exc}"
        return Verdict(BAD_INPUT, [msg])
    base = baseline["benchmarks"]
    missing = sorted(set(base) - set(now))
    extra = sorted(set(now) - set(base))
    if missing or extra:
        lines = ["the baseline is of a different benchmark set:"]
        lines += [f"  missing from this run (in the baseline): {n}" for n in missing]
        lines += [f"  extra in this run (not in the baseline): {n}" for n in extra]
        lines.append(f"if the set changed on purpose, {RECORD_HINT}")
        return Verdict(BAD_INPUT, lines)
    # a benchmark is judged only on a measurement whose own calibration was stable: one that ran
    # while the machine scattered has no verdict, but never hides another benchmark's regression
    unstable = unstable_benchmarks(run, max_spread, max_drift)
    unstable_again = unstable_benchmarks(confirm, max_spread, max_drift) if confirm else {}
    head = f"{'benchmark (ratio = time / calibration, lower quartiles)':70s} {'baseline':>9s} {'now':>9s} {'change':>8s}"
    lines = [head + ("  confirmed" if again else "")]
    slower, faster, undecided = [], [], []
    for name in sorted(now):
        b, r = float(base[name]["ratio"]), now[name]["ratio"]
        change = r / b - 1.0
        mark = ""
        memory_bound = now[name]["memory_bound"] or bool(base[name].get("memory_bound"))
        tol = memory_tolerance if memory_bound else tolerance
        if name in unstable:
            undecided += unstable[name]
            mark = "  no verdict (calibration unstable)"
        elif change > tol:
            change2 = again[name]["ratio"] / b - 1.0 if name in again else None
            if name in unstable_again:
                undecided += unstable_again[name]
                mark = "  not confirmed (calibration unstable while confirming)"
            elif change2 is None or change2 > tol:
                slower.append(name)
                mark = "  SLOWER" + (f" (again {100 * change2:+.1f}%)" if change2 is not None else "")
            else:
                mark = f"  not confirmed (again {100 * change2:+.1f}%)"
        elif change < (1.0 / (1.0 + tol) - 1.0 if memory_bound else -tolerance):  # memory-bound: 2.5x faster
            faster.append(name)
            mark = "  faster"
        if memory_bound and not mark:
            mark = f"  (memory-bound: bound +{100 * tol:.0f} %)"
        shown = name.removeprefix("benchmarks/")
        lines.append(f"{shown:70s} {b:9.4g} {r:9.4g} {100 * change:+7.1f}%{mark}")
    if slower:
        lines.append(f"REGRESSION: {len(slower)} benchmark(s) grew by more than their bound ({100 * tolerance:.0f} %; "
                     f"{100 * memory_tolerance:.0f} % if memory-bound) over the baseline (ratio = time / "
                     f"calibration){' in every measurement' if again else ''}: {', '.join(slower)}")
        if undecided:
            lines.append(f"(and {len(undecided)} calibration problem(s) left other benchmarks without a verdict)")
        return Verdict(REGRESSION, lines, slower)
    if undecided:
        return Verdict(UNSTABLE, ["unstable machine: the calibration varies too much for a verdict "
                                  "(not a regression; rerun on a quieter machine):", *[f"  {p}" for p in undecided],
                                  *lines])
    lines.append(f"pass: {len(now)} benchmarks within their bounds of the baseline (+{100 * tolerance:.0f} %; "
                 f"+{100 * memory_tolerance:.0f} % if memory-bound)")
    if faster:
        lines.append(f"{len(faster)} benchmark(s) got faster by more than {100 * tolerance:.0f} % "
                     f"({100 * (1 - 1 / (1 + memory_tolerance)):.0f} % if memory-bound): "
                     f"{', '.join(faster)}; if that is a kept improvement, {RECORD_HINT}")
    return Verdict(PASS, lines)


def make_baseline(runs: list[dict], max_spread: float = MAX_SPREAD, max_drift: float = MAX_DRIFT,
                  meta: dict | None = None) -> dict:
    """A baseline from one or more runs of the same set: the median ratio of each benchmark.

    Raises :class:`GateInputError` when a run is unstable or the runs differ in set or timer.
    """
    if not runs:
        raise GateInputError("no runs to record a baseline from")
    per_run = []
    timers = set()
    for i, run in enumerate(runs, start=1):
        timers.add(run_timer(run))
        r = ratios(run)
        unstable = instability(run, max_spread, max_drift)
        if unstable:
            raise GateInputError(f"run {i} of {len(runs)} was unstable, no baseline written:\n  "
                                 + "\n  ".join(unstable))
        per_run.append(r)
    if len(timers) != 1:
        raise GateInputError(f"the runs used different timers: {sorted(timers)}")
    names = set(per_run[0])
    for i, r in enumerate(per_run[1:], start=2):
        if set(r) != names:
            raise GateInputError(f"run {i} has a different benchmark set: "
                                 f"missing {sorted(names - set(r))}, extra {sorted(set(r) - names)}")
    benches = {}
    for n in sorted(names):
        rs = [r[n]["ratio"] for r in per_run]
        benches[n] = {"ratio": _median(rs), "time_s": _median([r[n]["time_s"] for r in per_run]),
                      "median_s": _median([r[n]["median_s"] for r in per_run]), "ratio_runs": rs}
        if any(r[n]["memory_bound"] for r in per_run):
            benches[n]["memory_bound"] = True
    cal = {}
    for run in runs:
        for b in run["benchmarks"]:
            for k, xs in b["extra_info"]["calibration_s"].items():
                cal.setdefault(k, []).extend(xs)
    return {"format": FORMAT, "timer": TIMER, "runs": len(runs), **(meta or {}),
            "calibration_s": {k: lower_quartile(v) for k, v in sorted(cal.items())}, "benchmarks": benches}


# -- running the suite ------------------------------------------------------------


def run_suite(json_path: Path, only=(), extra_args=()) -> int:
    """Run the gate suite once (or only the benchmarks ``only`` names, pytest node ids relative to the
    repository root); the pytest-benchmark JSON goes to ``json_path``. Returns pytest's exit code."""
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.unlink(missing_ok=True)
    targets = list(only) or [str(HERE)]
    cmd = [sys.executable, "-m", "pytest", *targets, "-m", "gate", "--benchmark-only", f"--benchmark-timer={TIMER}",
           f"--benchmark-json={json_path}", "--benchmark-columns=min,median,max,rounds", "-q", "-p", "no:cacheprovider",
           *extra_args]
    print("+", " ".join(cmd) if not only else f"{cmd[0]} -m pytest {len(only)} benchmark(s) ...", flush=True)
    return subprocess.run(cmd, cwd=ROOT).returncode


def measure(json_path: Path, retries: int, max_spread: float, max_drift: float, only=()) -> tuple[int, dict | None]:
    """One gate run: the suite (or ``only``), then each benchmark whose calibration was unstable measured
    again, up to ``retries`` times, each new measurement replacing the old. Returns pytest's exit code and
    the merged run (also written to ``json_path``); the run may still hold unstable benchmarks."""
    rc = run_suite(json_path, only)
    if rc != 0:
        return rc, None
    run = _load(json_path)
    for attempt in range(1, retries + 1):
        bad = unstable_benchmarks(run, max_spread, max_drift)
        if not bad:
            break
        print(f"gate: {len(bad)} benchmark(s) ran while the calibration was unstable; measuring them again "
              f"({attempt} of {retries}):", flush=True)
        for name, why in bad.items():
            print(f"  {why[0]}" + (f" (+{len(why) - 1} more)" if len(why) > 1 else ""), flush=True)
        again = json_path.with_name(f"{json_path.stem}.retry{attempt}.json")
        rc = run_suite(again, sorted(bad))
        if rc != 0:
            return rc, None
        run = merge(run, _load(again))
    _write_json_atomic(run, json_path)
    return 0, run


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise GateInputError(f"{path}: no such file") from None
    except json.JSONDecodeError as exc:
        raise GateInputError(f"{path}: not JSON ({exc})") from None


def _meta() -> dict:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        rev = "unknown"
    return {"recorded_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"), "git_revision": rev,
            "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                        "python": platform.python_version()}}


def _write_json_atomic(obj: dict, path: Path) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(obj, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks/gate.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("check", "baseline", "compare"):
        p = sub.add_parser(name)
        p.add_argument("--baseline", type=Path, default=BASELINE)
        p.add_argument("--max-spread", type=float, default=MAX_SPREAD,
                       help="largest interquartile range / lower quartile of a benchmark's calibration samples")
        p.add_argument("--max-drift", type=float, default=MAX_DRIFT,
                       help="largest change of the calibration between the first and second half of a benchmark")
        if name != "baseline":
            p.add_argument("--tolerance", type=float, default=TOLERANCE, help="largest allowed growth of a ratio")
            p.add_argument("--memory-tolerance", type=float, default=MEMORY_TOLERANCE,
                           help="largest allowed growth of a memory-bound benchmark's ratio")
        if name != "compare":
            p.add_argument("--retries", type=int, default=RETRIES,
                           help="times a benchmark with an unstable calibration is measured again")
        if name == "check":
            p.add_argument("--no-confirm", dest="confirm", action="store_false",
                           help="report a regression without measuring the slower benchmarks a second time")
        if name == "compare":
            p.add_argument("run", type=Path, help="a pytest-benchmark --benchmark-json file of the gate suite")
            p.add_argument("--confirm", dest="confirm_run", type=Path, metavar="RUN.json",
                           help="a second measurement of the slower benchmarks (as `check` makes)")
        if name == "baseline":
            p.add_argument("--runs", type=int, default=BASELINE_RUNS, help="suite runs; the median ratio is kept")
            p.add_argument("--from", dest="from_runs", nargs="+", type=Path, metavar="RUN.json",
                           help="record from saved gate runs (pytest-benchmark JSON) instead of running the suite")
    a = ap.parse_args(argv)
    for key in ("max_spread", "max_drift", "tolerance", "memory_tolerance"):
        v = getattr(a, key, None)
        if v is not None and not (math.isfinite(v) and v > 0):
            print(f"gate: --{key.replace('_', '-')} must be a number > 0; got {v}", file=sys.stderr)
            return BAD_INPUT
    if getattr(a, "retries", 0) < 0 or getattr(a, "retries", 0) > 10:
        print(f"gate: --retries must be an integer from 0 to 10; got {a.retries}", file=sys.stderr)
        return BAD_INPUT
    if a.cmd == "baseline" and a.runs < 1:
        print(f"gate: --runs must be >= 1; got {a.runs}", file=sys.stderr)
        return BAD_INPUT

    if a.cmd == "baseline":
        runs = []
        if a.from_runs:
            try:
                runs = [_load(p) for p in a.from_runs]
            except GateInputError as exc:
                print(f"gate: {exc}", file=sys.stderr)
                return BAD_INPUT
        for i in range(1, 0 if a.from_runs else a.runs + 1):
            rc, run = measure(LAST_RUN_DIR / f"baseline-run{i}.json", a.retries, a.max_spread, a.max_drift)
            if rc != 0:
                print(f"gate: the benchmark suite failed (pytest exit {rc}) in run {i}; no baseline written",
                      file=sys.stderr)
                return SUITE_FAILED
            runs.append(run)
        try:
            base = make_baseline(runs, a.max_spread, a.max_drift, _meta())
        except GateInputError as exc:
            print(f"gate: {exc}", file=sys.stderr)
            return UNSTABLE if "unstable" in str(exc) else BAD_INPUT
        _write_json_atomic(base, a.baseline)
        print(f"gate: wrote {a.baseline} ({len(base['benchmarks'])} benchmarks, median ratio of {len(runs)} runs); "
              "commit it")
        return PASS

    # check / compare: a missing baseline is reported before any benchmark runs
    if not a.baseline.is_file():
        print(f"gate: no baseline at {a.baseline}: {RECORD_HINT}", file=sys.stderr)
        return BAD_INPUT
    confirm = None
    try:
        baseline = _load(a.baseline)
        if a.cmd == "compare":
            run = _load(a.run)
            confirm = _load(a.confirm_run) if a.confirm_run else None
        else:
            rc, run = measure(LAST_RUN_DIR / "last.json", a.retries, a.max_spread, a.max_drift)
            if rc != 0:
                print(f"gate: the benchmark suite failed (pytest exit {rc}); no verdict", file=sys.stderr)
                return SUITE_FAILED
    except GateInputError as exc:
        print(f"gate: {exc}", file=sys.stderr)
        return BAD_INPUT
    v = compare(run, baseline, a.tolerance, a.max_spread, a.max_drift, confirm, a.memory_tolerance)
    if a.cmd == "check" and a.confirm and v.code == REGRESSION:
        # a regression must show in CONFIRMATIONS further measurements of the same benchmarks (one
        # false alarm in nine unchanged runs under load 10-11 with a single measurement; on this
        # machine an unchanged tree's reservation inserts once measured +29.5 %: docs/benchmarks.md)
        slower = v.slower  # grown on a stable calibration (one without a verdict is not measured again)
        confirm = None
        for k in range(1, CONFIRMATIONS + 1):
            print(v.text, flush=True)
            print(f"gate: measuring the {len(slower)} slower benchmark(s) again to confirm ({k} of {CONFIRMATIONS})",
                  flush=True)
            rc, again = measure(LAST_RUN_DIR / f"confirm{k}.json", a.retries, a.max_spread, a.max_drift, slower)
            if rc != 0:
                print(f"gate: the benchmark suite failed (pytest exit {rc}) while confirming; no verdict",
                      file=sys.stderr)
                return SUITE_FAILED
            # each benchmark's latest measurement: a regression grew in the run and in every confirmation
            confirm = merge(confirm, again) if confirm else again
            v = compare(run, baseline, a.tolerance, a.max_spread, a.max_drift, confirm, a.memory_tolerance)
            if v.code != REGRESSION:
                break
            slower = v.slower
    print(v.text, file=sys.stdout if v.code == PASS else sys.stderr)
    return v.code


if __name__ == "__main__":
    sys.exit(main())
