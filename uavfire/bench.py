"""The Hydra entry point: ``python -m uavfire.bench planner=improved_astar city=dual``.

Composes ``conf/config.yaml`` (groups ``city/``, ``planner/``, ``uav/``, ``fire/``),
checks every value before any work (a bad one exits 2 with a message naming the
key), runs the experiment and writes its rows to the results store under ``out``.
``--multirun`` sweeps (``make sweep``) run one job per override combination.
"""

from __future__ import annotations

import sys

import hydra
from omegaconf import DictConfig, OmegaConf

from uavfire.config import CONF_DIR, ConfigError, register, resolve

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


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from uavfire.results import ResultsError

    try:
        summaries = run(cfg)
    except (ConfigError, ResultsError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    skipped = sum(s["skipped"] for s in summaries)
    print(f"done: {len(summaries) - skipped} run(s) written, {skipped} already present, out={cfg.out}")


if __name__ == "__main__":
    main()
