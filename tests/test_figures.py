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
