"""Figures of the report, drawn only from the results store (matplotlib, Agg).

Paper-ready: every figure is written as PDF (vector) and as PNG at 300 dpi, in the
Okabe-Ito colour-blind-safe palette (:data:`PALETTE`), with planners by their display
names (:func:`display_name`), axis units, and no figure numbers in titles (the paper
numbers its figures itself).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never open a window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import PathCollection  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
import shapely  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from uavfire.atomic import save_figure  # noqa: E402

PLANNER_ORDER = ("astar", "improved_astar", "weighted_astar", "rrt_star", "apf", "sipp")
CITY_ORDER = ("small", "dual", "large")

#: Okabe & Ito (2008), distinguishable with every common colour-vision deficiency (black last)
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")
#: planner ids -> the names a paper prints (a plug-in keeps its own name)
DISPLAY_NAMES = {"astar": "Exact A*", "improved_astar": "Improved A*", "weighted_astar": "Weighted A*",
                 "rrt_star": "RRT*", "apf": "APF", "sipp": "SIPP"}
#: raster copies of every figure
PNG_DPI = 300

plt.rcParams.update({"axes.prop_cycle": matplotlib.cycler(color=PALETTE), "font.size": 9, "axes.titlesize": 10,
                     "savefig.dpi": PNG_DPI, "pdf.fonttype": 42})  # 42: TrueType fonts, editable in a PDF


def display_name(label: str) -> str:
    """``improved_astar b=0.5`` -> ``Improved A* b=0.5``: a planner config's label as printed."""
    head, _, rest = str(label).partition(" ")
    return DISPLAY_NAMES.get(head, head) + (f" {rest}" if rest else "")


def colour(i: int) -> str:
    return PALETTE[i % len(PALETTE)]


def ordered(values, order) -> list:
    vals = list(dict.fromkeys(values))
    return [v for v in order if v in vals] + sorted(v for v in vals if v not in order)


def planner_order(labels) -> list:
    """Planner config labels (``improved_astar b=0.5``) in :data:`PLANNER_ORDER` of their planner, then by label."""
    vals = list(dict.fromkeys(labels))
    rank = {p: i for i, p in enumerate(PLANNER_ORDER)}
    return sorted(vals, key=lambda v: (rank.get(str(v).split(" ")[0], len(rank)), str(v)))


def save(fig, path: Path) -> Path:
    """Write ``path`` (PNG, 300 dpi) and the same figure as PDF beside it, each atomically."""
    path = Path(path)
    save_figure(fig, path.with_suffix(".pdf"), dpi=PNG_DPI, close=False)
    return save_figure(fig, path, dpi=PNG_DPI)


def fig4_fires(fires: pd.DataFrame, path: Path) -> Path:
    """Fig. 4: fires per repetition of each group (city), stacked by fire class (mean; min-max of the total)."""
    groups = ordered(fires.index, CITY_ORDER)
    f = fires.loc[groups]
    classes = [c.removeprefix("mean_") for c in f.columns if c.startswith("mean_")]
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    bottom = np.zeros(len(groups))
    colours = {"commercial_highrise": "tab:orange", "dense_residential": "tab:blue"}
    for c in classes:
        vals = f[f"mean_{c}"].to_numpy(dtype=float)
        ax.bar(groups, vals, bottom=bottom, color=colours.get(c, "tab:grey"), label=c.replace("_", " "))
        bottom += vals
    err = np.vstack([f["mean"] - f["min"], f["max"] - f["mean"]])
    ax.errorbar(groups, f["mean"], yerr=err, fmt="none", ecolor="black", capsize=4)
    ax.set_ylabel("fires per repetition")
    ax.set_title("Fires studied by class (mean, min-max of the total)")
    if classes:
        ax.legend(fontsize=8)
    return save(fig, path)


#: points of the common x grids of Fig. 5 (log-spaced iterations and seconds)
CURVE_POINTS = 60
#: the columns of :func:`convergence_curves` (and of ``fig5_convergence.csv``)
CURVE_COLUMNS = ["group", "label", "reference", "axis", "x", "legs", "solved", "q25", "median", "q75"]


def _leg_reference(traces: pd.DataFrame, legs: pd.DataFrame | None, groups: pd.DataFrame) -> pd.DataFrame:
    """``traces`` with ``group, group_label, label`` and ``ref_m``, the cost each leg's trace is divided by.

    ``ref_m`` is exact A*'s planned length on the same leg (``initial_length_m`` of the
    group's reference config, :func:`uavfire.report.tables.reference_hashes`, joined on
    ``city, seed, fire_id, uav``) when the group holds exact A* legs, and ``reference``
    says ``exact A*``; otherwise it is the leg's own final cost (``reference = final``).
    A leg of an A* group without an ok exact A* counterpart gets ``ref_m = NaN`` (left out).
    """
    from uavfire.report.tables import EXACT

    g = groups[["config_hash", "group", "group_label", "label"]]
    t = traces.merge(g, on="config_hash", how="inner", validate="many_to_one")
    leg = ["city", "seed", "fire_id", "uav"]
    final = t.sort_values("iteration").groupby(["group", "config_hash", *leg])["cost_m"].last().rename("final_m")
    t = t.merge(final.reset_index(), on=["group", "config_hash", *leg], how="left")
    t["reference"], t["ref_m"] = "final", t["final_m"]
    if legs is not None and len(legs):
        lg = legs.merge(g, on="config_hash", how="inner", validate="many_to_one")
        lg = lg[(lg["planner"] == EXACT) & (lg["status"] == "ok")]
        if len(lg):
            ref_hash = lg.groupby("group")["config_hash"].min()  # as tables.reference_hashes picks it
            lg = lg[lg["config_hash"].isin(ref_hash.values)]
            ref = lg[["group", *leg, "initial_length_m"]].rename(columns={"initial_length_m": "astar_m"})
            t = t.merge(ref, on=["group", *leg], how="left", validate="many_to_one")
            has = t["group"].isin(ref_hash.index)
            t.loc[has, "reference"] = "exact A*"
            t.loc[has, "ref_m"] = t.loc[has, "astar_m"]
    return t


def _step_values(it: np.ndarray, cost: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The best cost of one leg at each ``x`` (its rows are the step function: the last row at
    or before ``x``; ``inf`` before the first solution; the final cost after the search ended)."""
    k = np.searchsorted(it, x, side="right") - 1
    out = np.full(x.shape, np.inf)
    out[k >= 0] = cost[k[k >= 0]]
    return out


def convergence_curves(traces: pd.DataFrame, legs: pd.DataFrame | None, groups: pd.DataFrame,
                       points: int = CURVE_POINTS) -> pd.DataFrame:
    """Fig. 5's data: the best cost of every leg relative to its reference, against iterations and time.

    For each group (city), planner config and axis (``iterations``, ``time_s``), on a common
    log-spaced grid from the smallest to the largest value of any leg's rows, each leg's
    best cost so far (:func:`_step_values`) over its reference (:func:`_leg_reference`);
    ``solved`` is the share of legs with a solution by then, ``q25, median, q75`` the
    quartiles over the legs (a leg not yet solved counts as ``inf``, so a quartile is
    ``inf`` until that share of legs is solved). Columns :data:`CURVE_COLUMNS`.
    """
    if traces is None or traces.empty:
        return pd.DataFrame(columns=CURVE_COLUMNS)
    t = _leg_reference(traces, legs, groups)
    t = t[np.isfinite(t["ref_m"]) & (t["ref_m"] > 0)]
    rows = []
    leg = ["city", "seed", "fire_id", "uav"]
    for (group, label), sub in t.groupby(["group_label", "label"], sort=False):
        reference = sub["reference"].iloc[0]
        # each leg's rows in iteration order, sliced from whole columns by the groupby's
        # positions (a DataFrame per leg cost 3 s for the paper sweep's 3,424 legs)
        s = sub.sort_values("iteration")
        it, el = s["iteration"].to_numpy(np.float64), s["elapsed_s"].to_numpy(np.float64)
        cost, ref = s["cost_m"].to_numpy(np.float64), s["ref_m"].to_numpy(np.float64)
        per_leg = [(it[i], el[i], cost[i] / ref[i[0]]) for i in s.groupby(["config_hash", *leg]).indices.values()]
        for axis, col in (("iterations", 0), ("time_s", 1)):
            xs = np.concatenate([p[col] for p in per_leg])
            lo, hi = max(xs.min(), 1.0 if axis == "iterations" else 1e-6), max(xs.max(), 1e-6)
            grid = np.geomspace(lo, hi, points) if hi > lo else np.array([hi])
            vals = np.vstack([_step_values(p[col], p[2], grid) for p in per_leg])
            q = np.percentile(vals, [25, 50, 75], axis=0, method="lower")
            for i, x in enumerate(grid):
                rows.append({"group": group, "label": label, "reference": reference, "axis": axis, "x": float(x),
                             "legs": len(per_leg), "solved": float(np.isfinite(vals[:, i]).mean()),
                             "q25": q[0, i], "median": q[1, i], "q75": q[2, i]})
    return pd.DataFrame(rows, columns=CURVE_COLUMNS)


def fig5_convergence(curves: pd.DataFrame, path: Path) -> Path:
    """Fig. 5: anytime convergence, from the ``leg_traces`` table (:func:`convergence_curves`).

    One column per group (city), never pooled; rows: best cost over the reference against
    iterations, the same against wall time, and the share of legs solved against time.
    A line per planner config with a trace (RRT*): the median over the legs, the band
    between the quartiles. Planners without a trace (A* variants, APF) have no line.
    """
    groups = ordered(curves["group"], CITY_ORDER) if len(curves) else []
    ncol = max(len(groups), 1)
    fig, axes = plt.subplots(3, ncol, figsize=(3.6 * ncol, 8.4), squeeze=False)
    if not groups:
        for ax in axes[:, 0]:
            ax.set_axis_off()
        axes[0][0].text(0.5, 0.5, "no anytime cost trace in these results\n(leg_traces is empty: no RRT* run)",
                        ha="center", va="center", transform=axes[0][0].transAxes)
    for c, g in enumerate(groups):
        sub = curves[curves["group"] == g]
        labels = planner_order(sub["label"])
        ref = sub["reference"].iloc[0]
        for k, p in enumerate(labels):
            col = colour(PLANNER_ORDER.index(p.split(" ")[0]) if p.split(" ")[0] in PLANNER_ORDER else k)
            for r, axis in ((0, "iterations"), (1, "time_s")):
                d = sub[(sub["label"] == p) & (sub["axis"] == axis)]
                ax = axes[r][c]
                lo, med, hi = (np.where(np.isfinite(d[q]), d[q], np.nan) for q in ("q25", "median", "q75"))
                ax.fill_between(d["x"], lo, hi, color=col, alpha=0.25, linewidth=0)
                ax.plot(d["x"], med, color=col, label=f"{display_name(p)} (n = {int(d['legs'].iloc[0])} legs)")
            d = sub[(sub["label"] == p) & (sub["axis"] == "time_s")]
            axes[2][c].plot(d["x"], 100.0 * d["solved"], color=col, label=display_name(p))
        for r in range(3):
            axes[r][c].set_xscale("log")
            axes[r][c].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())  # decades only: no overlaps
            if r < 2:
                axes[r][c].axhline(1.0, color="grey", linewidth=0.8, linestyle=":")
        axes[0][c].set_title(g)
        axes[0][c].set_xlabel("iterations")
        axes[1][c].set_xlabel("wall time since the leg's query began (s)")
        axes[2][c].set_xlabel("wall time (s)")
        what = "exact A* on the same leg" if ref == "exact A*" else "the leg's final cost"
        for r in (0, 1):
            axes[r][c].set_ylabel(f"best cost / {what}")
        axes[2][c].set_ylabel("legs with a solution (%)")
        axes[2][c].set_ylim(0, 102)
        axes[0][c].legend(fontsize=7)
    fig.suptitle("Anytime convergence per leg: median and quartiles over the legs")
    fig.tight_layout()
    return save(fig, path)


def fig6_boxplots(rep: pd.DataFrame, path: Path) -> Path:
    """Total cost relative to exact A* over repetitions: a box per planner config, every repetition a point, n below.

    One panel per group (city or map), never pooled.
    """
    groups = ordered(rep["group_label"], CITY_ORDER)
    fig, axes = plt.subplots(1, len(groups), figsize=(3.6 * len(groups), 3.6), squeeze=False)
    rng = np.random.default_rng(0)  # the jitter of the points (fixed: the same report twice is the same picture)
    for ax, g in zip(axes[0], groups):
        sub = rep[rep.group_label == g]
        labels = planner_order(sub["label"])
        data = [sub[sub.label == p]["total_cost"].dropna().to_numpy() for p in labels]
        ax.boxplot(data, widths=0.55, showfliers=False, medianprops={"color": "black"},
                   tick_labels=[f"{display_name(p)}\nn = {len(d)}" for p, d in zip(labels, data)])
        for k, d in enumerate(data):
            ax.scatter(k + 1 + rng.uniform(-0.15, 0.15, len(d)), d, s=10, color=colour(k), alpha=0.8, zorder=3,
                       linewidths=0)
        ax.axhline(1.0, color="grey", linewidth=0.8, linestyle=":")
        ax.set_title(g)
        ax.tick_params(axis="x", rotation=30, labelsize=8)
    axes[0][0].set_ylabel("total cost / exact A* (ratio, per repetition)")
    fig.suptitle("Total cost over repetitions, relative to exact A* on the same fires (n = repetitions)")
    fig.tight_layout()
    return save(fig, path)


def _has_polygons(b: pd.DataFrame) -> bool:
    """A real city's table: every building has its footprint polygon (Monte Carlo cities: empty)."""
    return "footprint_wkt" in b.columns and len(b) > 0 and bool((b["footprint_wkt"].astype(str) != "").all())


def _footprints(b: pd.DataFrame) -> list[np.ndarray]:
    """Closed outer rings (n, 2) of each building: its polygon (an OSM city) or its rectangle."""
    if _has_polygons(b):
        geoms = shapely.from_wkt(b["footprint_wkt"].to_numpy())
        # a multipolygon is drawn by its largest part
        polys = [max(getattr(g, "geoms", [g]), key=lambda p: p.area) for g in geoms]
        return [np.asarray(p.exterior.coords)[:, :2] for p in polys]
    return [np.array([(x - w / 2, y - d / 2), (x + w / 2, y - d / 2), (x + w / 2, y + d / 2), (x - w / 2, y + d / 2),
                      (x - w / 2, y - d / 2)]) for x, y, w, d in zip(b.x_m, b.y_m, b.width_m, b.depth_m)]


def path_styles(traj: pd.DataFrame) -> dict:
    """A line style per (fire, UAV): each fire its colour (the palette, in fire order), each UAV of it its dash."""
    dashes = ["-", "--", ":", "-."]
    fires = sorted(traj["fire_id"].unique()) if len(traj) else []
    styles = {}
    for i, f in enumerate(fires):
        for j, u in enumerate(sorted(traj.loc[traj.fire_id == f, "uav"].unique())):
            styles[(f, u)] = {"color": colour(i), "linestyle": dashes[j % len(dashes)], "linewidth": 1.1}
    return styles


def _legend(ax, traj: pd.DataFrame, max_fires: int = 6) -> None:
    """Fires by colour (the first ``max_fires``) and UAVs by dash, plus the base."""
    from matplotlib.lines import Line2D

    styles = path_styles(traj)
    fires = sorted(traj["fire_id"].unique())
    handles = [Line2D([], [], color=styles[(f, sorted(traj.loc[traj.fire_id == f, "uav"].unique())[0])]["color"],
                      label=f"fire {f}") for f in fires[:max_fires]]
    uavs = sorted(traj["uav"].unique())
    handles += [Line2D([], [], color="0.3", linestyle=["-", "--", ":", "-."][j % 4], label=f"UAV {u}")
                for j, u in enumerate(uavs[:4])]
    ax.legend(handles=handles + [h for h in ax.get_legend_handles_labels()[0] if h.get_label() == "base"],
              loc="upper right", fontsize=7, ncol=2)


def city_paths(buildings: pd.DataFrame, traj: pd.DataFrame, title: str, path_top: Path, path_3d: Path):
    """A city with its UAV paths: top view (footprints by height) and a 3D view."""
    b = buildings
    fig, ax = plt.subplots(figsize=(7, 7))
    # the paths a PatchCollection of Polygon(ring) holds (Path(ring, closed=True), the ring closed first),
    # without building a Polygon patch per building (4,000 in a large city: 0.7 s)
    paths = [MplPath(r if len(r) > 1 and (r[0] == r[-1]).all() else np.concatenate([r, r[:1]]), closed=True)
             for r in _footprints(b)]
    pc = PathCollection(paths, cmap="viridis", linewidth=0)
    pc.set_array(b.height_m.to_numpy())
    ax.add_collection(pc)
    fig.colorbar(pc, ax=ax, shrink=0.7, label="building height (m)")
    styles = path_styles(traj)
    for (fire, uav), t in traj.groupby(["fire_id", "uav"]):
        ax.plot(t.x_m, t.y_m, **styles[(fire, uav)])
    if len(traj):
        start = traj.sort_values("t_s").iloc[0]
        ax.plot(start.x_m, start.y_m, marker="^", color="black", markersize=9, label="base")
        _legend(ax, traj)
    ax.set_xlim(b.x_m.min() - 200, b.x_m.max() + 200)
    ax.set_ylim(b.y_m.min() - 200, b.y_m.max() + 200)
    ax.set_aspect("equal")
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    ax.set_title(f"{title}: top view")
    save(fig, path_top)

    fig = plt.figure(figsize=(8, 6))
    ax = fig.add_subplot(projection="3d")
    # draw in zorder, not by mplot3d's depth sort, which puts the paths behind the buildings
    ax.computed_zorder = False
    # the tallest buildings carry the picture; thousands of bars would hide the paths
    tall = b.nlargest(min(len(b), 600), "height_m")
    colors = plt.cm.viridis(tall.height_m / max(tall.height_m.max(), 1.0))
    if _has_polygons(tall):  # a real city: extrude the polygons
        faces, fc = [], []
        for ring, h, col in zip(_footprints(tall), tall.height_m, colors):
            faces.append([(x, y, h) for x, y in ring])
            faces += [[(*ring[i], 0.0), (*ring[i + 1], 0.0), (*ring[i + 1], h), (*ring[i], h)] for i in range(len(ring) - 1)]
            fc += [col] * len(ring)
        # no autoscaling from the faces (mplot3d overflows on them); the limits are the city's
        ax.add_collection3d(Poly3DCollection(faces, facecolors=fc, alpha=0.25, linewidths=0, zorder=1), autolim=False)
        limits = {"xlim": (b.x_m.min(), b.x_m.max()), "ylim": (b.y_m.min(), b.y_m.max()),
                  "zlim": (0, max(b.height_m.max(), traj.z_m.max() if len(traj) else 0.0, 1.0))}
        ax.set(**limits)
    else:
        ax.bar3d(tall.x_m - tall.width_m / 2, tall.y_m - tall.depth_m / 2, 0, tall.width_m, tall.depth_m,
                 tall.height_m, color=colors, alpha=0.25, shade=True, zorder=1)
    for (fire, uav), t in traj.groupby(["fire_id", "uav"]):
        ax.plot(t.x_m, t.y_m, t.z_m, zorder=5, **{**styles[(fire, uav)], "linewidth": 1.4})
    if _has_polygons(tall):
        ax.set(**limits)  # the paths lie inside them; keep the city's extent
    if len(traj):
        _legend(ax, traj)
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    ax.set_zlabel("altitude (m)")
    ax.set_title(f"{title}: 3D view ({len(tall)} tallest buildings)")
    save(fig, path_3d)
    return path_top, path_3d
