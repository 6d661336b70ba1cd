"""``python -m uavfire.report RESULTS_DIR``: write RESULTS_DIR/report/."""

from __future__ import annotations

import argparse
import logging
import sys

from uavfire import log as ulog
from uavfire.report import make_report
from uavfire.report.tables import Normalisation
from uavfire.results import ResultsError

log = logging.getLogger(__name__)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m uavfire.report", description=__doc__)
    ap.add_argument("results_dir", help="a results directory written by uavfire.bench")
    ap.add_argument("--w-length", type=float, default=0.5, help="weight of normalised C1 (path length)")
    ap.add_argument("--w-time", type=float, default=0.5, help="weight of normalised C2 (response time)")
    ulog.add_arguments(ap)
    a = ap.parse_args(argv)
    ulog.configure(a)
    try:
        norm = Normalisation(a.w_length, a.w_time)
        out = make_report(a.results_dir, norm, warn=log.warning, parallel=True)
    except (ResultsError, ValueError) as exc:
        log.error("%s", exc)
        return 2
    log.info("report written to %s", out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
