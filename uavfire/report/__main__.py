"""``python -m uavfire.report RESULTS_DIR``: write RESULTS_DIR/report/."""

from __future__ import annotations

import argparse
import sys

from uavfire.report import make_report
from uavfire.report.tables import Normalisation
from uavfire.results import ResultsError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m uavfire.report", description=__doc__)
    ap.add_argument("results_dir", help="a results directory written by uavfire.bench")
    ap.add_argument("--w-length", type=float, default=0.5, help="weight of normalised C1 (path length)")
    ap.add_argument("--w-time", type=float, default=0.5, help="weight of normalised C2 (response time)")
    a = ap.parse_args(argv)
    try:
        norm = Normalisation(a.w_length, a.w_time)
        out = make_report(a.results_dir, norm, warn=lambda msg: print(f"warning: {msg}", file=sys.stderr))
    except (ResultsError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"report written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
