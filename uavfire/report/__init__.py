"""The report: the paper's Table 2 and Fig. 4-6, paired statistics, gaps and pictures.

``python -m uavfire.report RESULTS_DIR [--w-length W] [--w-time W]`` reads the
results store and writes ``RESULTS_DIR/report/``. The report is built in a
temporary directory beside it and renamed into place, so a failure never leaves a
half report. The normalisation of the total cost is documented in
:mod:`uavfire.report.tables` and can be changed without re-running experiments.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pandas as pd

from uavfire.report import figures, tables
from uavfire.results import ResultsError, ResultStore


def _markdown(df: pd.DataFrame, floatfmt: str = ".4g") -> str:
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.itertuples(index=False):
        cells = [format(v, floatfmt) if isinstance(v, float) else str(v) for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def make_report(results_dir, norm: tables.Normalisation = tables.Normalisation()) -> Path:
    """Write ``results_dir/report/``; returns its path.

    Raises
    ------
    ResultsError
        If ``results_dir`` is not a directory or holds no complete run.
    """
    root = Path(results_dir)
    if not root.is_dir():
        raise ResultsError(f"{results_dir}: not a directory; give a results directory written by uavfire.bench")
    store = ResultStore(root)
    missions = tables.with_total_cost(store.load("missions"), norm)
    final = root / "report"
    tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=root))
    try:
        rep = tables.per_repetition(missions)
        sections = []

        def emit(name: str, title: str, df: pd.DataFrame, index: bool = False, markdown: bool = True):
            df = df.reset_index() if index else df
            df.to_csv(tmp / f"{name}.csv", index=False)
            body = _markdown(df) if markdown else f"{len(df)} rows in `{name}.csv`.\n"
            sections.append(f"## {title}\n\n{body}")

        emit("table2_total_cost", "Table 2: mean normalised total cost (planner x city)",
             tables.table2(missions), index=True)
        emit("success_rate", "Share of missions solved", tables.success_table(missions), index=True)
        emit("status_counts", "Missions per status", tables.status_counts(missions))
        fires = tables.fires_per_city(missions)
        emit("fig4_fires", "Fires per repetition (Fig. 4)", fires, index=True)
        emit("fig5_convergence", "Iterations to converge (Fig. 5)", tables.convergence_table(missions))
        emit("repetitions", "Total cost per repetition (Fig. 6)", rep, markdown=False)
        planners = set(missions["planner"])
        ref = tables.REFERENCE_PLANNER if tables.REFERENCE_PLANNER in planners else "astar"
        emit("paired", f"Paired comparison with {ref} (Wilcoxon signed-rank, bootstrap 95 % CI of the mean "
             "difference; positive = costs more than the reference)", tables.paired_comparison(missions, ref))
        emit("optimality_gap", "Improved A* against exact A* on the same fires", tables.optimality_gap(missions))
        emit("violations", "Share of missions with constraint violations", tables.violation_rates(missions))
        figures.fig4_fires(fires, tmp / "fig4_fires.png")
        figures.fig5_convergence(missions, tmp / "fig5_convergence.png")
        figures.fig6_boxplots(rep, tmp / "fig6_total_cost.png")
        pictures = _city_picture(store, tmp)
        header = (f"# uavfire report\n\nResults: `{root}`; runs: {len(store.runs())}; missions: {len(missions)}.\n"
                  f"Total cost = {norm.w_length} * C1/scale1 + {norm.w_time} * C2/scale2 per city "
                  "(see uavfire/report/tables.py).\n\n"
                  "![Fig. 4](fig4_fires.png) ![Fig. 5](fig5_convergence.png) ![Fig. 6](fig6_total_cost.png)\n"
                  + "".join(f"![{p.stem}]({p.name})\n" for p in pictures) + "\n")
        (tmp / "report.md").write_text(header + "\n".join(sections))
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return final


def _city_picture(store: ResultStore, out: Path) -> list[Path]:
    """Top and 3D views of the first city with trajectories (largest city type first)."""
    cities = store.load("cities")
    if cities.empty:
        return []
    traj = store.load("trajectories")
    traj = traj[~traj["smoothed"]]
    for city in figures.ordered(set(cities["city"]), ("large", "dual", "small")):  # presets first, then real cities
        sub = traj[traj["city"] == city]
        seeds = sorted(set(cities.loc[cities["city"] == city, "seed"]) & set(sub["seed"]))
        if not seeds:
            continue
        seed = int(seeds[0])
        t = sub[sub["seed"] == seed]
        prefer = [p for p in (tables.REFERENCE_PLANNER, "astar") if p in set(t["planner"])]
        t = t[t["planner"] == (prefer[0] if prefer else sorted(t["planner"].unique())[0])]
        buildings = store.city(city, seed)
        return list(figures.city_paths(buildings, t, f"{city} city, seed {seed}, {t['planner'].iloc[0]}",
                                       out / f"city_{city}_top.png", out / f"city_{city}_3d.png"))
    return []
