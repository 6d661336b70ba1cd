"""Paper-ready figures: PDF and 300-dpi PNG, colour-blind-safe colours, display names, Fig. 6 points and n,
Table 2 in LaTeX, Markdown from pandas, city pictures with a colour per fire and paths over the buildings."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from uavfire.report import figures


@pytest.fixture
def captured(monkeypatch):
    """The figures a drawing function saves (and the files, written for real)."""
    figs = []
    real = figures.save

    def save(fig, path):
        figs.append(fig)
        return real(fig, path)
    monkeypatch.setattr(figures, "save", save)
    return figs


def rep_frame():
    rows = []
    for label, base in (("astar", 1.0), ("improved_astar b=0.5", 1.05), ("rrt_star", 1.3)):
        for seed in range(5 if label != "rrt_star" else 3):
            rows.append({"group_label": "small", "label": label, "total_cost": base + 0.01 * seed, "seed": seed})
    return pd.DataFrame(rows)


def test_every_figure_is_a_pdf_and_a_300_dpi_png(tmp_path, captured):
    out = figures.fig6_boxplots(rep_frame(), tmp_path / "fig6.png")
    assert out == tmp_path / "fig6.png"
    assert (tmp_path / "fig6.pdf").read_bytes()[:5] == b"%PDF-"
    dpi = Image.open(out).info["dpi"]
    assert dpi == pytest.approx((300, 300), abs=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig6.pdf", "fig6.png"]


def test_fig6_shows_every_repetition_and_n_with_display_names(tmp_path, captured):
    figures.fig6_boxplots(rep_frame(), tmp_path / "f.png")
    ax = captured[0].axes[0]
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert labels == ["Exact A*\nn = 5", "Improved A* b=0.5\nn = 5", "RRT*\nn = 3"]
    points = [c for c in ax.collections if len(c.get_offsets())]
    assert [len(c.get_offsets()) for c in points] == [5, 5, 3]
    colours = {tuple(np.round(c.get_facecolor()[0][:3], 3)) for c in points}
    assert len(colours) == 3  # one palette colour per planner
    assert "(ratio" in ax.get_ylabel() and "Fig." not in captured[0]._suptitle.get_text()


def test_display_names_and_palette():
    assert figures.display_name("astar") == "Exact A*"
    assert figures.display_name("improved_astar b=0.5") == "Improved A* b=0.5"
    assert figures.display_name("my_plugin") == "my_plugin"
    # Okabe-Ito: the eight colours of the palette, no two alike
    assert len(set(figures.PALETTE)) == 8 and figures.PALETTE[0] == "#0072B2"


def test_city_pictures_colour_fires_and_dash_uavs_and_draw_paths_over_buildings(tmp_path, captured):
    b = pd.DataFrame({"x_m": [50.0, 150.0], "y_m": [50.0, 50.0], "width_m": [20.0, 20.0], "depth_m": [20.0, 20.0],
                      "height_m": [40.0, 80.0]})
    t = np.linspace(0, 1, 5)
    traj = pd.concat([pd.DataFrame({"fire_id": f, "uav": u, "t_s": t, "x_m": 10 + 100 * t + 5 * u, "y_m": 10 + 30 * f + t,
                                    "z_m": 30 + 60 * t}) for f in (0, 1) for u in (0, 1)], ignore_index=True)
    top, d3 = figures.city_paths(b, traj, "small city, seed 0, Exact A*", tmp_path / "top.png", tmp_path / "3d.png")
    assert top.is_file() and d3.is_file() and (tmp_path / "top.pdf").is_file() and (tmp_path / "3d.pdf").is_file()
    ax_top = captured[0].axes[0]
    lines = [ln for ln in ax_top.get_lines() if len(ln.get_xdata()) == 5]
    style = {(ln.get_color(), ln.get_linestyle()) for ln in lines}
    assert len(lines) == 4 and len(style) == 4
    assert len({c for c, _ in style}) == 2 and len({s for _, s in style}) == 2  # a colour per fire, a dash per UAV
    ax3 = next(a for a in captured[1].axes if a.name == "3d")
    assert ax3.computed_zorder is False  # drawn in zorder order: paths after (over) the buildings
    paths = [ln for ln in ax3.get_lines() if len(ln.get_xdata()) == 5]
    assert len(paths) == 4 and min(ln.get_zorder() for ln in paths) > max(c.get_zorder() for c in ax3.collections)
    assert ax3.get_zlabel() == "altitude (m)"


def test_report_markdown_and_latex(tmp_path):
    from uavfire.report import _latex, _markdown

    df = pd.DataFrame({"planner": ["Exact A*", "Improved A* b=0.5"], "total / A*": ["1.000 [1.000, 1.000]", "0.981"],
                       "share_%": [1.0, 2.5]})
    md = _markdown(df)
    assert md.splitlines()[0].startswith("| planner") and md.splitlines()[1].startswith("|--")
    tex = _latex(df, "Table 2")
    assert "\\toprule" in tex and "\\bottomrule" in tex and "Improved A* b=0.5" in tex
    assert "share\\_\\%" in tex  # LaTeX specials escaped


def trace_tables():
    """leg_traces, legs and groups of two cities: RRT* legs that improve from 2x to 1.1x exact
    A* (small, with exact A* legs) and, on dual (no exact A*), against their own final cost."""
    groups = pd.DataFrame({"config_hash": ["A", "R", "D"], "group": [0, 0, 1], "group_label": ["small", "small", "dual"],
                           "label": ["astar", "rrt_star", "rrt_star"]})
    rows, legs = [], []
    for city, h in (("small", "R"), ("dual", "D")):
        for fire in range(4):
            for uav in (0, 1):
                ref = 100.0 + 10 * fire
                # a first solution at iteration 10 * (fire + 1), then one improvement, then the end
                for it, t, c in ((10 * (fire + 1), 0.01 * (fire + 1), 2.0 * ref), (500, 0.05, 1.1 * ref),
                                 (1000, 0.2, 1.1 * ref)):
                    rows.append({"run_id": h, "config_hash": h, "seed": 0, "fire_id": fire, "uav": uav,
                                 "iteration": it, "elapsed_s": t, "cost_m": c, "city": city, "planner": "rrt_star"})
                if city == "small":
                    legs.append({"config_hash": "A", "seed": 0, "fire_id": fire, "uav": uav, "status": "ok",
                                 "initial_length_m": ref, "city": "small", "planner": "astar"})
    return pd.DataFrame(rows), pd.DataFrame(legs), groups


def test_convergence_curves_are_the_quartiles_of_the_step_functions():
    traces, legs, groups = trace_tables()
    cur = figures.convergence_curves(traces, legs, groups, points=40)
    assert list(cur.columns) == figures.CURVE_COLUMNS
    small = cur[cur.group == "small"]
    assert (small.reference == "exact A*").all() and (cur[cur.group == "dual"].reference == "final").all()
    it = small[small.axis == "iterations"]
    assert (it.legs == 8).all() and it.x.iloc[0] == pytest.approx(10) and it.x.iloc[-1] == pytest.approx(1000)
    # before any first solution nothing is solved; at iteration 25 the legs of fires 0 and 1 are
    at = lambda d, x: d.iloc[int(np.argmin(np.abs(np.log(d.x) - np.log(x))))]  # noqa: E731
    assert at(it, 10).solved == pytest.approx(2 / 8)
    row = it[(it.x >= 20) & (it.x < 30)].iloc[0]
    assert row.solved == pytest.approx(4 / 8) and row.q25 == pytest.approx(2.0) and not np.isfinite(row.q75)
    end = it.iloc[-1]
    assert end.solved == 1.0 and end.q25 == end["median"] == end.q75 == pytest.approx(1.1)
    dual = cur[(cur.group == "dual") & (cur.axis == "time_s")].iloc[-1]
    assert dual["median"] == pytest.approx(1.0)  # the final cost over itself
    # an A* group's leg without an ok exact A* counterpart is left out, not divided by NaN
    fewer = figures.convergence_curves(traces, legs[legs.fire_id != 3], groups)
    assert (fewer[fewer.group == "small"].legs == 6).all()
    assert figures.convergence_curves(traces.iloc[:0], legs, groups).empty


def test_fig5_plots_median_and_quartiles_per_city_against_iterations_and_time(tmp_path, captured):
    traces, legs, groups = trace_tables()
    figures.fig5_convergence(figures.convergence_curves(traces, legs, groups), tmp_path / "f5.png")
    fig = captured[0]
    axes = np.array(fig.axes).reshape(3, 2)
    assert [ax.get_title() for ax in axes[0]] == ["small", "dual"]
    assert "exact A*" in axes[0][0].get_ylabel() and "final cost" in axes[0][1].get_ylabel()
    assert axes[0][0].get_xlabel() == "iterations" and "(s)" in axes[1][0].get_xlabel()
    for ax in axes[:2].ravel():
        assert len(ax.collections) == 1 and len([ln for ln in ax.get_lines() if ln.get_label()[0] != "_"]) == 1
    assert "RRT* (n = 8 legs)" in [t.get_text() for t in axes[0][0].get_legend().get_texts()]
    assert (tmp_path / "f5.pdf").is_file()
    # no trace at all (A* only): a figure that says so, still written
    figures.fig5_convergence(figures.convergence_curves(None, None, groups), tmp_path / "empty.png")
    assert "no anytime cost trace" in captured[1].axes[0].texts[0].get_text()
