"""The Hydra entry point: ``python -m uavfire.bench planner=improved_astar city=dual``.

Composes ``conf/config.yaml`` (groups ``city/``, ``planner/``, ``uav/``, ``fire/``),
checks every value before any work (a bad one exits 2 with a message naming the
key), runs the experiment and writes its rows to the results store under ``out``.
``--multirun`` sweeps (``make sweep``) run one job per override combination.
"""

from __future__ import annotations

from uavfire.resources import hold_gc, release_gc

if __name__ == "__main__":  # the command, not an import: no collections among its imports (hold_gc)
    hold_gc()

import copy
import json
import logging
import sys
import time
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict

from uavfire import jobs
from uavfire.atomic import check_dir_writable, write_text
from uavfire.config import CONF_PATH, register, resolve
from uavfire.errors import ConfigError, ResultsError
from uavfire.log import duration, eta

register()
log = logging.getLogger(__name__)

#: set once Hydra has composed the config and handed it to us (see :func:`cli`)
_composed = False
#: the stages of a run's ``timings_s`` (docs/results.md), in the summary's column order
STAGES = ("city_s", "airspace_s", "warmup_s", "planning_s", "deconfliction_s", "smoothing_checks_s", "write_s")


def run(cfg: DictConfig) -> list[dict]:
    """Resolve, validate and run one experiment; raises ConfigError / ResultsError on bad input.

    Every check that needs no scenario runs first, the output directories
    included; nothing is created until the first file of a complete run is written.
    """
    # every value is checked before the run's modules load: the schemas need neither numba nor
    # pandas, so a bad value exits 2 in 1.2-1.8 s instead of 2.1-3 s (tests/test_imports.py)
    c = resolve(cfg)
    from uavfire.experiment import run_experiment
    from uavfire.io.movingai import MapFormatError
    from uavfire.results import ResultStore

    release_gc()  # imports and composition done (hold_gc)
    config = OmegaConf.to_container(cfg, resolve=True)
    config.pop("hydra", None)
    check_outputs(c)
    store = ResultStore(c.out)
    try:
        return run_experiment(c, config, store, progress=_report)
    except MapFormatError as exc:
        raise ConfigError(str(exc)) from None


def check_outputs(c) -> None:
    """Refuse an ``out`` whose run directories could not be written, before any work.

    Checks ``out`` itself, the manifests' ``_runs/``, each table's partition
    directory ``<table>/city=<city>/planner=<planner>/`` and, for a city, its
    ``cities/city=<city>/``: each must be a directory or creatable (nothing is
    created here).
    """
    from uavfire.experiment import map_label
    from uavfire.results import RUN_TABLES, ResultStore

    store = ResultStore(c.out)
    label = map_label(c.map) if c.map else c.city.name
    planner = getattr(c.planner, "name", "")
    dirs = [store.root, store.manifest_path("x").parent]
    dirs += [store.run_path(t, "x", label, planner).parent for t in RUN_TABLES]
    if not c.map:
        dirs.append(store.root / "cities" / f"city={label}")
    for d in dirs:
        check_dir_writable("out", c.out, d)


def _report(summary: dict) -> None:
    log.info("seed %s: %s/%s missions ok (run %s)", summary["seed"], summary["ok"], summary["missions"],
             summary["run_id"])


def sweep_size(config: DictConfig) -> int | None:
    """How many jobs a multirun launches (Hydra's basic sweeper), or None for another sweeper."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    sweeper = config.hydra.sweeper
    if sweeper.get("_target_") != f"{BasicSweeper.__module__}.{BasicSweeper.__name__}":
        return None
    params = [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items()]
    overrides = OverridesParser.create().parse_overrides(params + list(config.hydra.overrides.task))
    return sum(len(batch) for batch in BasicSweeper.split_arguments(overrides, None))


def _progress_dir(sweep_dir) -> Path:
    return Path(sweep_dir, "_progress")


def sweep_progress(sweep_dir) -> str:
    """``sweep: 3/10 jobs done, 1 failed, 2 min 10 s elapsed, ETA 5 min 03 s`` from the sweep directory.

    Every job that ends leaves ``_progress/<job>.json`` (and ``_failures/<job>.json`` when it
    failed); ``_progress/sweep.json`` holds the start time and the number of jobs, so any job,
    on any host that sees the directory, can tell how far the sweep is.
    """
    d = _progress_dir(sweep_dir)
    try:
        start = json.loads((d / "sweep.json").read_text())
    except (OSError, ValueError):
        start = {}
    done = len([p for p in d.glob("*.json") if p.name != "sweep.json"])
    failed = len(list(Path(sweep_dir, "_failures").glob("*.json")))
    total = start.get("jobs")
    elapsed = time.time() - float(start.get("start", time.time()))
    if total is None:
        return f"sweep: {done} jobs done, {failed} failed, {duration(elapsed)} elapsed"
    return (f"sweep: {done}/{total} jobs done, {failed} failed, {duration(elapsed)} elapsed, "
            f"ETA {eta(elapsed, done, total)}")


def _compose_representatives_only() -> None:
    """Make Hydra's basic sweeper check a batch by :func:`representative_jobs` (this process only).

    Called when a uavfire multirun starts, before Hydra builds its sweeper: Hydra has no
    hook for how a sweeper validates, and a sweeper of our own would have to be a
    ``hydra_plugins`` package, which an editable install does not let Hydra discover.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    BasicSweeper.validate_batch_is_legal = _validate_representatives


def representative_jobs(batch, is_group) -> list[list[str]]:
    """The jobs of a sweep batch whose composition checks every job's overrides.

    Hydra's basic sweeper composes every job of a batch before launching any (to refuse a
    bad override before work starts): 300 compositions of 0.37 s each on one core, two
    minutes of the paper sweep with the other core idle. What can fail to compose is a
    group option that does not exist, a value of the wrong type or a key the schema lacks,
    and which keys and types exist depends only on the group options chosen. So each job
    whose *group signature* has not been seen is kept (every combination of swept group
    options is composed, with the values that job carries), and each job carrying a value
    override not seen yet (each value is composed once, against the first group
    combination that carries it). A value override under a swept group's package
    (``planner.w`` while ``planner`` is swept) belongs to the signature, since its schema
    changes with the group option. The paper sweep (20 seeds x 3 cities x 5 planners)
    composes 34 jobs instead of 300.

    ``batch`` is a list of jobs, each a list of ``key=value`` strings; ``is_group(key)``
    says whether a key names a config group.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parser = OverridesParser.create()
    kept, groups_seen, values_seen = [], set(), set()
    for job in batch:
        parsed = parser.parse_overrides(list(job))
        swept_groups = {o.key_or_group for o in parsed if is_group(o.key_or_group)}

        def in_signature(key: str) -> bool:
            return key in swept_groups or any(key.startswith(g + ".") for g in swept_groups)

        signature = tuple(text for text, o in zip(job, parsed) if in_signature(o.key_or_group))
        values = [text for text, o in zip(job, parsed) if not in_signature(o.key_or_group)]
        if signature not in groups_seen or any(v not in values_seen for v in values):
            kept.append(list(job))
            groups_seen.add(signature)
            values_seen.update(values)
    return kept


def _validate_representatives(sweeper, batch) -> None:
    """``BasicSweeper.validate_batch_is_legal`` composing :func:`representative_jobs` only.

    Each is composed as a job will be (:class:`uavfire.jobs.JobComposer`), so a job that
    differs from an earlier one only in values costs a copy, not a composition.
    """
    from uavfire.jobs import JobComposer

    loader = sweeper.hydra_context.config_loader
    composer = JobComposer(loader)
    global _composed
    try:
        for job in representative_jobs(batch, loader.repository.group_exists):
            composer.compose(sweeper.config, list(job))
    except BaseException:
        _remove_refused_sweep(sweeper.config.hydra.sweep.dir)
        raise
    _composed = True  # every job composes: a failure from now on is a job's (exit 1), not bad input


#: the first directory above a multirun's sweep directory that existed when it started
_sweep_root: Path | None = None


def _first_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists() and path.parent != path:
        path = path.parent
    return path


def _remove_refused_sweep(sweep_dir) -> None:
    """Remove what a multirun refused before its first job wrote: nothing is left behind.

    Hydra's basic sweeper creates the sweep directory and its ``multirun.yaml`` before it
    checks the jobs, and :class:`SweepReport` adds ``_progress/sweep.json``. When the check
    refuses a job, those go, and so do the directories created for them (up to the first
    one that existed when the sweep started, typically inside ``out``).
    """
    import shutil

    d = Path(sweep_dir).absolute()
    if not d.is_dir() or {p.name for p in d.iterdir()} - {"multirun.yaml", "_progress"}:
        return  # not only what the start wrote: leave it
    if {p.name for p in (d / "_progress").glob("*")} - {"sweep.json"}:
        return
    shutil.rmtree(d)
    stop = _sweep_root or d.parent
    p = d.parent
    while p != stop and stop in p.parents and p.is_dir() and not any(p.iterdir()):
        p.rmdir()
        p = p.parent


class SweepReport(Callback):
    """Hydra callback: check a multirun's base config first, report failed jobs last.

    One failing job never stops the others: :func:`main` records its error in
    ``<sweep dir>/_failures/<job>.json`` and returns. Every job that ends logs how far
    the sweep is (jobs done / total, failures, ETA; :func:`sweep_progress`) and which runs
    it wrote. At the end of the multirun the time per planner and stage is logged
    (:func:`sweep_time_summary`), then the failures are listed and the process exits 1.
    """

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        global _composed, _sweep_root
        _sweep_root = _first_existing(Path(config.hydra.sweep.dir))
        release_gc()  # a sweep's parent collects as usual (its jobs may run elsewhere, never calling run)
        _compose_representatives_only()
        jobs.install()  # the joblib launcher composes each group signature once per worker
        # the swept keys are checked per job; everything else can fail before any job runs
        base = copy.deepcopy(config)
        with open_dict(base):
            del base["hydra"]
        try:
            c = resolve(base)
            # the results directory and its manifests; the partitions depend on swept keys (checked per job)
            check_dir_writable("out", c.out, Path(c.out) / "_runs")
        except ConfigError as exc:
            log.error("%s", exc)
            sys.exit(2)
        total = sweep_size(config)
        if total is None:  # another sweeper: its jobs are composed without our check (below)
            _composed = True
        write_text(json.dumps({"start": time.time(), "jobs": total}), _progress_dir(config.hydra.sweep.dir) / "sweep.json")
        if total is not None:
            log.info("sweep: %d jobs", total)

    def on_job_end(self, config: DictConfig, job_return=None, **kwargs) -> None:
        hc = HydraConfig.get()
        if hc.mode != RunMode.MULTIRUN:
            return
        write_text(json.dumps({"job": hc.job.num, "end": time.time()}), _progress_dir(hc.sweep.dir) / f"{hc.job.num}.json")
        log.info("%s", sweep_progress(hc.sweep.dir))

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        summary = sweep_time_summary(config.hydra.sweep.dir)
        if summary:
            log.info("%s", summary)
        failures = sorted(Path(config.hydra.sweep.dir, "_failures").glob("*.json"))
        if not failures:
            log.info("sweep: every job completed")
            return
        lines = [f"sweep: {len(failures)} job(s) failed:"]
        for f in failures:
            rec = json.loads(f.read_text())
            lines.append(f"  job {rec['job']} [{' '.join(rec['overrides'])}]: {rec['error']}")
        log.error("%s", "\n".join(lines))
        sys.exit(1)


def sweep_time_summary(sweep_dir) -> str:
    """Where a sweep's time went, per planner and per stage, from its runs' manifests.

    Each job's ``_timings/<job>.json`` (written by :func:`main`) names the runs it wrote
    (runs already present cost nothing and are left out); each run's manifest holds its ``timings_s``
    (docs/results.md). Seconds are summed over the runs of a planner (wall time inside
    the jobs: with parallel jobs their sum exceeds the sweep's elapsed time); ``share``
    is each planner's part of the total. Empty when no job wrote a run with timings.
    """
    from uavfire.results import ResultStore

    rows: dict[str, dict[str, float]] = {}
    counts: dict[str, int] = {}
    for f in sorted(Path(sweep_dir, "_timings").glob("*.json")):
        try:
            runs = json.loads(f.read_text()).get("runs", [])
        except (OSError, ValueError):
            continue
        for r in runs:
            try:
                man = json.loads(ResultStore(r["out"]).manifest_path(r["run_id"]).read_text())
            except (OSError, ValueError, KeyError):
                continue
            t = man.get("timings_s")
            if not isinstance(t, dict):
                continue
            label = str(man.get("planner", "?"))
            acc = rows.setdefault(label, dict.fromkeys(STAGES, 0.0))
            for k in STAGES:
                acc[k] += float(t.get(k, 0.0))
            counts[label] = counts.get(label, 0) + 1
    if not rows:
        return ""
    total = {k: sum(r[k] for r in rows.values()) for k in STAGES}
    grand = sum(total.values())
    names = [k[:-2] for k in STAGES]
    head = f"{'planner':<16}{'runs':>5}" + "".join(f"{n:>{max(9, len(n) + 1)}}" for n in names) + f"{'total':>9}{'share':>7}"
    lines = ["sweep time by planner and stage (seconds summed over the runs this sweep wrote):", head]

    def line(label, n, r):
        tot = sum(r.values())
        cells = "".join(f"{r[k]:>{max(9, len(k[:-2]) + 1)}.1f}" for k in STAGES)
        share = f"{100 * tot / grand:>6.0f}%" if grand > 0 else f"{'-':>7}"
        return f"{label:<16}{n:>5}{cells}{tot:>9.1f}{share}"

    for label in sorted(rows):
        lines.append(line(label, counts[label], rows[label]))
    lines.append(line("all", sum(counts.values()), total))
    return "\n".join(lines)


def record_failure(sweep_dir, job: int, overrides: list, exc: BaseException) -> Path:
    """Write ``<sweep_dir>/_failures/<job>.json`` whole or not at all (a temporary name, then a rename)."""
    err = str(exc) if isinstance(exc, ConfigError) else "".join(traceback.format_exception_only(exc)).strip()
    rec = {"job": job, "overrides": list(overrides), "error": err}
    path = write_text(json.dumps(rec, indent=1), Path(sweep_dir, "_failures", f"{job}.json"))
    log.error("job %s failed: %s", job, err)
    return path


def _record_failure(exc: BaseException) -> None:
    hc = HydraConfig.get()
    record_failure(hc.sweep.dir, hc.job.num, list(hc.overrides.task), exc)


@hydra.main(config_path=CONF_PATH, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    global _composed
    _composed = True

    multirun = HydraConfig.get().mode == RunMode.MULTIRUN
    try:
        summaries = run(cfg)
    except (ConfigError, ResultsError) as exc:
        if multirun:
            return _record_failure(exc)
        log.error("%s", exc)
        sys.exit(2)
    except Exception as exc:  # noqa: BLE001 - a multirun goes on; a single run shows the traceback
        if multirun:
            log.exception("job %s raised", HydraConfig.get().job.num)
            return _record_failure(exc)
        raise
    skipped = sum(s["skipped"] for s in summaries)
    if multirun:  # for the sweep's time summary: which runs this job wrote
        hc = HydraConfig.get()
        runs = [{"out": str(Path(cfg.out).resolve()), "run_id": s["run_id"]} for s in summaries if not s["skipped"]]
        write_text(json.dumps({"job": hc.job.num, "runs": runs}), Path(hc.sweep.dir, "_timings", f"{hc.job.num}.json"))
    log.info("done: %d run(s) written, %d already present, out=%s", len(summaries) - skipped, skipped, cfg.out)


#: command-line options that add or replace config files (one of them could set ``hydra.mode``)
_CONFIG_OPTIONS = ("--config-dir", "-cd", "--config-path", "-cp", "--config-name", "-cn")


def mode_needs_config(overrides, argv) -> bool:
    """Whether a command's ``hydra.mode`` could come from its config, not only from ``--multirun``.

    Only a ``hydra...`` or ``experiment=`` override (``hydra.mode=``, ``hydra.searchpath=``, an
    experiment file, which is ``@package _global_``) or an option that adds or replaces config
    files can set it: uavfire's own ``conf/config.yaml`` leaves it unset (tests/test_bench.py
    checks), and its group options are packaged under their group, never under ``hydra``.
    """
    if any(a.split("=", 1)[0] in _CONFIG_OPTIONS for a in argv):
        return True
    for o in overrides:
        key = o.split("=", 1)[0].lstrip("+~")
        if key.split(".", 1)[0].split("/", 1)[0] in ("hydra", "experiment"):
            return True
    return False


def _probe_mode_only_when_needed() -> None:
    """Skip Hydra's first composition of a command whose ``hydra.mode`` no config can set.

    Hydra composes every command twice: once to read ``hydra.mode`` (``Hydra.get_mode``), then
    to run it; a composition costs 0.3-0.5 s, a tenth of a single run's cold start to its first
    plan (docs/benchmarks.md). ``get_mode`` returns None when the config leaves the mode unset,
    and Hydra then takes it from ``--multirun``, so answering None without composing changes
    nothing unless :func:`mode_needs_config` says a config could set it. A bad override still
    fails, in the composition that runs the command, with the same message.
    """
    from hydra._internal.hydra import Hydra

    if getattr(Hydra.get_mode, "_uavfire", False):
        return
    probe = Hydra.get_mode

    def get_mode(self, config_name, overrides):
        if mode_needs_config(overrides, sys.argv[1:]):
            return probe(self, config_name, overrides)
        return None

    get_mode._uavfire = True
    Hydra.get_mode = get_mode


def _was_composed() -> bool:
    """Whether Hydra composed a config and handed it to us, as either copy of this module saw it.

    ``python -m uavfire.bench`` runs this file twice: as ``__main__`` (:func:`cli`, and
    :func:`main` in a single run or a basic-launcher sweep) and as ``uavfire.bench``, the
    module of the :class:`SweepReport` callback, which is all a joblib sweep's parent runs.
    """
    mod = sys.modules.get("uavfire.bench")
    return _composed or bool(getattr(mod, "_composed", False))


def cli() -> None:
    """``python -m uavfire.bench``: :func:`main`, with bad input exiting 2 wherever it is found.

    Hydra reports a config it cannot compose (a wrong type such as ``days=abc``, an
    unknown group option ``planner=nope``, an unknown key ``foo=1``) and exits 1,
    before any of our code runs and before anything is written. That is bad input
    too, so it exits 2 here like every other refusal; an exit 1 after composition
    (a multirun with failed jobs) is left alone.
    """
    _probe_mode_only_when_needed()
    try:
        main()
    except SystemExit as exc:
        if exc.code == 1 and not _was_composed():
            sys.exit(2)
        raise


if __name__ == "__main__":
    cli()
