"""The report: the paper's Table 2 and Fig. 4-6, paired statistics, gaps and pictures.

``python -m uavfire.report RESULTS_DIR [--w-length W] [--w-time W]`` reads the
results store and writes ``RESULTS_DIR/report/``. The report is built in a
temporary directory beside it and renamed into place, so a failure never leaves a
half report. The normalisation of the total cost is documented in
:mod:`uavfire.report.tables` and can be changed without re-running experiments.
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import tempfile
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np
import pandas as pd

from uavfire.report import figures, tables
from uavfire.results import ResultsError, ResultStore


def _markdown(df: pd.DataFrame, floatfmt: str = ".4g") -> str:
    """A GitHub-flavoured Markdown table (pandas' ``to_markdown``)."""
    return df.to_markdown(index=False, floatfmt=floatfmt, tablefmt="github") + "\n"


def _latex(view: pd.DataFrame, caption: str) -> str:
    """A booktabs LaTeX table of formatted cells (pandas' ``Styler.to_latex``), special characters escaped."""
    styler = view.style.hide(axis="index").format(escape="latex").format_index(escape="latex", axis=1)
    return styler.to_latex(hrules=True, caption=caption.replace("%", r"\%"), position="htbp",
                           column_format="l" * len(view.columns))


#: with ``make_report(parallel=True)`` (the CLI), a results directory with at least this many runs has its
#: city picture and Fig. 4 and 6 drawn in a second process while this one makes the tables and Fig. 5
#: (docs/benchmarks.md, "The report's time"); a smaller one draws everything here: the second process's
#: start and imports cost about 2 s of CPU
PARALLEL_MIN_RUNS = 50


def _warm_up() -> None:
    """Nothing: the worker's first job, so that it imports this module (matplotlib, pandas) while the
    parent still checks the store."""


class _Job:
    """A figure job: drawn now, here (``future`` None), or in the worker; :meth:`result` waits for it
    (and draws it here if the worker died: killed, out of memory)."""

    def __init__(self, fn, args, future: Future | None = None):
        self.fn, self.args, self.future = fn, args, future
        self.value = fn(*args) if future is None else None

    def result(self):
        if self.future is not None:
            try:
                return self.future.result()
            except BrokenProcessPool:
                self.future, self.value = None, self.fn(*self.args)
        return self.value


class _Drawer:
    """Runs figure jobs in one spawned worker process (no threads inherited), or here when ``parallel``
    is False or no process can be started. The files are the same either way: each figure is drawn
    from its own data, and the worker imports :mod:`uavfire.report.figures` (its rcParams) as this one."""

    def __init__(self, parallel: bool):
        self._pool = None
        if parallel:
            try:
                self._pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
                self._pool.submit(_warm_up)
            except (OSError, NotImplementedError, ImportError, BrokenProcessPool):
                self.close()
                self._pool = None

    def submit(self, fn, *args) -> _Job:
        if self._pool is not None:
            try:
                return _Job(fn, args, self._pool.submit(fn, *args))
            except BrokenProcessPool:
                pass
        return _Job(fn, args)

    def close(self, cancel: bool = False) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=cancel)


def make_report(results_dir, norm: tables.Normalisation = tables.Normalisation(), warn=None,
                parallel: bool = False) -> Path:
    """Write ``results_dir/report/``; returns its path.

    ``warn(message)`` is called for every damaged run (docs/results.md): the report
    covers the intact runs and lists the damaged ones.

    ``parallel``: draw the city picture and Fig. 4 and 6 in a second process when the
    directory holds at least :data:`PARALLEL_MIN_RUNS` runs (the same files). The CLI
    asks for it; a library caller must then guard its script's top level with
    ``if __name__ == "__main__":``, as for any spawned process (the worker imports it).

    Raises
    ------
    ResultsError
        If ``results_dir`` is not a directory, holds no intact run, or its runs hold
        no mission at all (nothing to report: the CLI exits 2).
    """
    root = Path(results_dir)
    if not root.is_dir():
        raise ResultsError(f"{results_dir}: not a directory; give a results directory written by uavfire.bench")
    n_runs = sum(1 for _ in (root / "_runs").glob("*.json")) if (root / "_runs").is_dir() else 0
    drawer = _Drawer(parallel=parallel and n_runs >= PARALLEL_MIN_RUNS and (os.cpu_count() or 1) > 1)
    try:
        return _make_report(root, norm, warn, drawer)
    finally:
        drawer.close(cancel=True)  # waits for a running job: nothing writes into the report after this


def _make_report(root: Path, norm: tables.Normalisation, warn, drawer: _Drawer) -> Path:
    store = ResultStore(root)
    damaged = store.damaged() + store.city_damage()
    for d in damaged:
        if warn is not None:
            warn(f"damaged: {d} (left out; the next bench with this run's config reruns it)")
    raw = store.load("missions")
    runs = store.runs()
    if raw.empty:
        raise ResultsError(f"{root}: {len(runs)} intact run(s) hold 0 missions (no fire in the simulated period?); "
                           "nothing to report")
    groups = tables.config_groups(runs)
    missions = tables.annotate(raw, groups, norm)
    final = root / "report"
    tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=root))
    try:
        pictures = drawer.submit(_city_picture_at, root, tmp, runs)
        rep = tables.per_repetition(missions)
        sections = []

        def emit(name: str, title: str, df: pd.DataFrame, index: bool = False, markdown: bool = True,
                 note: str = "", view: pd.DataFrame | None = None):
            df = df.reset_index() if index else df
            df.to_csv(tmp / f"{name}.csv", index=False)
            body = _markdown(df if view is None else view) if markdown else f"{len(df)} rows in `{name}.csv`.\n"
            sections.append(f"## {title}\n\n{note}{body}")

        gt = tables.groups_table(groups, missions)
        emit("groups", "Experiment groups (never pooled; each reported apart)", gt,
             note="A group is one city or map with one fire model, fleet, UAV and `days`; its rows are "
                  "planner configs (`config_hash`), paired fire by fire. " +
                  (f"**This directory mixes {len(gt)} groups.**\n\n" if len(gt) > 1 else "\n\n"))
        t2 = tables.table2(missions)
        lacking = int(t2["fires_without_exact"].sum())
        no_exact = gt[~gt["exact_astar"]]["group"].tolist()
        emit("table2_total_cost", "Table 2: cost relative to exact A* on the same fire, and raw C1 / C2",
             t2, view=_table2_view(t2), note=(
                 f"Per fire: C1 (eq. 7) and C2 (eq. 10, from the fire's report) of the flown paths divided by "
                 f"exact A*'s on the same fire; total = {norm.w_length:g} x length ratio + {norm.w_time:g} x time "
                 "ratio (A* = 1). Mean over the ok fires [95 % bootstrap CI]. Only `ok` missions count "
                 "(the status table has the rest); the full table with every bound is `table2_total_cost.csv`. "
                 "docs/report.md explains why the paper's absolute numbers cannot be reproduced.\n\n"
                 + (f"**{lacking} ok mission(s) had no ok exact A* mission on the same fire: their ratios are "
                    "NaN.**\n\n" if lacking else "")
                 + (f"**No exact A* in group(s) {', '.join(no_exact)}: ratios there are NaN.**\n\n"
                    if no_exact else "")))
        (tmp / "table2_total_cost.tex").write_text(_latex(
            _table2_view(t2), "Cost relative to exact A* on the same fire: mean over the ok fires [95 % bootstrap CI]; "
                              "C1 (m) and C2 (s) raw."))
        emit("status_counts", "Missions per status (non-ok missions are excluded from the cost tables)",
             tables.status_counts(missions))
        emit("paired", "Paired comparison with exact A* (same fires; Wilcoxon signed-rank, bootstrap 95 % CI of "
             "the mean difference; positive = costs more than exact A*)", tables.paired_comparison(missions))
        fires = tables.fires_per_city(missions, tables.run_seeds(runs, groups))
        emit("fig4_fires", "Fires per repetition (Fig. 4)", fires, index=True)
        legs = store.load("legs")
        curves = figures.convergence_curves(store.load("leg_traces"), legs, groups)
        emit("fig5_convergence", "Anytime convergence (Fig. 5)", curves, markdown=False, note=(
            "From the `leg_traces` table (docs/results.md): each leg's best cost so far over exact A*'s planned "
            "length on the same leg (or over the leg's final cost in a group without exact A*), against "
            "iterations and wall time; median and quartiles over the legs per planner config and group, and the "
            "share of legs solved. Only planners that keep a cost trace (RRT*) appear. "))
        emit("convergence", "Iterations to converge", tables.convergence_table(missions))
        emit("repetitions", "Total cost per repetition (Fig. 6)", rep, markdown=False)
        emit("violations", "Share of ok missions with constraint violations", tables.violation_rates(missions))
        emit("resources", "Peak resident memory per run, and what the process held when it began "
             "(MiB; docs/results.md, \"What a run cost\")",
             tables.resources(runs, groups))
        emit("airspace", "Airspace: conflicts, waits and altitude shifts per mission, per fleet method",
             tables.airspace_table(missions, legs), note=(
                 "Means per mission over every mission: conflicts resolved on the way out, hover / ground waits "
                 "and their seconds, altitude shifts; the wait for free pool UAVs (`fleet.availability=shared`); "
                 "the separation violations the mission's own check found when it was planned (0 expected); "
                 "the share of missions whose time in the air overlaps another mission's. `python -m "
                 "uavfire.check` checks the stored sorties again, independently.\n\n"))
        if damaged:
            emit("damaged", "Damaged runs (left out; the next bench over this directory reruns them)",
                 pd.DataFrame([vars(d) for d in damaged]))
        jobs = [drawer.submit(figures.fig4_fires, fires, tmp / "fig4_fires.png"),
                drawer.submit(figures.fig6_boxplots, rep, tmp / "fig6_total_cost.png")]
        figures.fig5_convergence(curves, tmp / "fig5_convergence.png")
        pictures = pictures.result()
        for job in jobs:
            job.result()
        header = (f"# uavfire report\n\nResults: `{root}`; intact runs: {len(runs)}; missions: {len(missions)}; "
                  f"groups: {len(gt)}"
                  + (f"; **damaged runs: {len(damaged)}** (see the last section)" if damaged else "") + ".\n\n"
                  "![Fig. 4](fig4_fires.png) ![Fig. 5](fig5_convergence.png) ![Fig. 6](fig6_total_cost.png)\n"
                  "Every figure is also a PDF beside its PNG (300 dpi); Table 2 is also `table2_total_cost.tex`.\n\n"
                  + "".join(f"![{p.stem}]({p.name})\n" for p in pictures) + "\n")
        (tmp / "report.md").write_text(header + "\n".join(sections))
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    finally:
        drawer.close(cancel=True)  # a job still running writes into tmp: wait for it before removing tmp
        if tmp.exists():
            shutil.rmtree(tmp)
    return final


def _table2_view(t2: pd.DataFrame) -> pd.DataFrame:
    """Table 2 for reading: one cell per quantity, ``mean [lo, hi]``."""
    def cell(r, c, fmt):
        if not np.isfinite(r[c]):
            return "NaN"
        ci = f" [{r[c + '_lo']:{fmt}}, {r[c + '_hi']:{fmt}}]" if np.isfinite(r[c + "_lo"]) else ""
        return f"{r[c]:{fmt}}{ci}"

    rows = []
    for _, r in t2.iterrows():
        rows.append({"group": r["group"], "planner": figures.display_name(r["label"]), "ok / fires": f"{r['ok']} / {r['fires']}",
                     "no exact A*": r["fires_without_exact"], "total / A*": cell(r, "total_cost", ".3f"),
                     "length / A*": cell(r, "length_ratio", ".3f"), "time / A*": cell(r, "time_ratio", ".3f"),
                     "C1 (m)": cell(r, "c1_m", ".0f"), "C2 (s)": cell(r, "c2_s", ".1f")})
    return pd.DataFrame(rows)


def _city_picture_at(root: Path, out: Path, runs: list[dict]) -> list[Path]:
    """:func:`_city_picture` of the results directory ``root`` (a job of :class:`_Drawer`)."""
    return _city_picture(ResultStore(root), out, runs)


def _city_picture(store: ResultStore, out: Path, runs: list[dict] | None = None) -> list[Path]:
    """Top and 3D views of the first city with trajectories (largest city type first).

    ``runs``: the intact runs' manifests, if the caller has them (else :meth:`ResultStore.runs`).
    """
    cities = store.load("cities")
    if cities.empty:
        return []
    runs = store.runs() if runs is None else runs
    # sets of the unique values: iterating the 131,534 buildings' (Arrow) strings one by one took 0.4 s
    for city in figures.ordered(set(cities["city"].unique()), ("large", "dual", "small")):  # presets, then real cities
        # the first seed with flown paths: only its runs' trajectories are read
        for seed in sorted(set(cities.loc[cities["city"] == city, "seed"].unique().tolist())):
            mine = [r for r in runs if r["city"] == city and int(r["config"]["seed"]) == int(seed)]
            if not mine:
                continue
            t = store.load("trajectories", runs=mine)
            t = t[~t["smoothed"]]
            if len(t):
                break
        else:  # no seed of this city has a flown path
            continue
        seed = int(seed)
        prefer = [p for p in ("improved_astar", tables.EXACT) if p in set(t["planner"].unique())]
        t = t[t["planner"] == (prefer[0] if prefer else sorted(t["planner"].unique())[0])]
        buildings = store.city(city, seed, cities)  # from the table read above, not read again
        return list(figures.city_paths(buildings, t, f"{city} city, seed {seed}, "
                                       f"{figures.display_name(t['planner'].iloc[0])}",
                                       out / f"city_{city}_top.png", out / f"city_{city}_3d.png"))
    return []
