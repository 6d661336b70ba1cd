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

from uavfire.config import CONF_DIR, register, resolve
from uavfire.errors import ConfigError

register()


def run(cfg: DictConfig) -> list[dict]:
    """Resolve, validate and run one experiment; raises ConfigError / ResultsError on bad input."""
    from uavfire.experiment import run_experiment
    from uavfire.io.movingai import MapFormatError
    from uavfire.results import ResultsError, ResultStore, check_out_dir

    c = resolve(cfg)
    config = OmegaConf.to_container(cfg, resolve=True)
    config.pop("hydra", None)
    store = ResultStore(check_out_dir(c.out))
    try:
        return run_experiment(c, config, store, progress=_report)
    except MapFormatError as exc:
        raise ConfigError(str(exc)) from None
    except ResultsError:
        raise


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
        # the swept keys are checked per job; everything else can fail before any job runs
        base = copy.deepcopy(config)
        with open_dict(base):
            del base["hydra"]
        try:
            resolve(base)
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


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from uavfire.results import ResultsError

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


if __name__ == "__main__":
    main()
