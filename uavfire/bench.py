"""The Hydra entry point: ``python -m uavfire.bench planner=improved_astar city=dual``.

Composes ``conf/config.yaml`` (groups ``city/``, ``planner/``, ``uav/``, ``fire/``),
checks every value before any work (a bad one exits 2 with a message naming the
key), runs the experiment and writes its rows to the results store under ``out``.
``--multirun`` sweeps (``make sweep``) run one job per override combination.
"""

from __future__ import annotations

import copy
import json
import sys
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict

from uavfire.atomic import check_dir_writable
from uavfire.config import CONF_PATH, register, resolve
from uavfire.errors import ConfigError

register()

#: set once Hydra has composed the config and handed it to us (see :func:`cli`)
_composed = False


def run(cfg: DictConfig) -> list[dict]:
    """Resolve, validate and run one experiment; raises ConfigError / ResultsError on bad input.

    Every check that needs no scenario runs first, the output directories
    included; nothing is created until the first file of a complete run is written.
    """
    from uavfire.experiment import run_experiment
    from uavfire.io.movingai import MapFormatError
    from uavfire.results import ResultStore

    c = resolve(cfg)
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
    print(f"seed {summary['seed']}: {summary['ok']}/{summary['missions']} missions ok (run {summary['run_id']})",
          flush=True)


class SweepReport(Callback):
    """Hydra callback: check a multirun's base config first, report failed jobs last.

    One failing job never stops the others: :func:`main` records its error in
    ``<sweep dir>/_failures/<job>.json`` and returns. At the end of the multirun
    the failures are listed and the process exits 1.
    """

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        global _composed
        _composed = True
        # the swept keys are checked per job; everything else can fail before any job runs
        base = copy.deepcopy(config)
        with open_dict(base):
            del base["hydra"]
        try:
            c = resolve(base)
            # the results directory and its manifests; the partitions depend on swept keys (checked per job)
            check_dir_writable("out", c.out, Path(c.out) / "_runs")
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            sys.exit(2)

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        failures = sorted(Path(config.hydra.sweep.dir, "_failures").glob("*.json"))
        if not failures:
            print("sweep: every job completed", flush=True)
            return
        print(f"sweep: {len(failures)} job(s) failed:", file=sys.stderr)
        for f in failures:
            rec = json.loads(f.read_text())
            print(f"  job {rec['job']} [{' '.join(rec['overrides'])}]: {rec['error']}", file=sys.stderr)
        sys.exit(1)


def _record_failure(exc: BaseException) -> None:
    hc = HydraConfig.get()
    d = Path(hc.sweep.dir, "_failures")
    d.mkdir(parents=True, exist_ok=True)
    err = str(exc) if isinstance(exc, ConfigError) else "".join(traceback.format_exception_only(exc)).strip()
    rec = {"job": hc.job.num, "overrides": list(hc.overrides.task), "error": err}
    (d / f"{hc.job.num}.json").write_text(json.dumps(rec, indent=1))
    print(f"error (job {hc.job.num}): {err}", file=sys.stderr)


@hydra.main(config_path=CONF_PATH, config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from uavfire.results import ResultsError

    global _composed
    _composed = True

    multirun = HydraConfig.get().mode == RunMode.MULTIRUN
    try:
        summaries = run(cfg)
    except (ConfigError, ResultsError) as exc:
        if multirun:
            return _record_failure(exc)
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    except Exception as exc:  # noqa: BLE001 - a multirun goes on; a single run shows the traceback
        if multirun:
            traceback.print_exc()
            return _record_failure(exc)
        raise
    skipped = sum(s["skipped"] for s in summaries)
    print(f"done: {len(summaries) - skipped} run(s) written, {skipped} already present, out={cfg.out}")


def cli() -> None:
    """``python -m uavfire.bench``: :func:`main`, with bad input exiting 2 wherever it is found.

    Hydra reports a config it cannot compose (a wrong type such as ``days=abc``, an
    unknown group option ``planner=nope``, an unknown key ``foo=1``) and exits 1,
    before any of our code runs and before anything is written. That is bad input
    too, so it exits 2 here like every other refusal; an exit 1 after composition
    (a multirun with failed jobs) is left alone.
    """
    try:
        main()
    except SystemExit as exc:
        if exc.code == 1 and not _composed:
            sys.exit(2)
        raise


if __name__ == "__main__":
    cli()
