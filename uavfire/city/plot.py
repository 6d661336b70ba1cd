"""City pictures: a top-down height map and a fire-risk heat map (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never open a window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from uavfire.atomic import save_figure  # noqa: E402
from uavfire.city.layout import SUPPORT_RADII  # noqa: E402

_COLOURS = {"commercial": "tab:red", "highrise_residential": "tab:blue", "single_storey": "tab:green", "villa": "tab:purple"}


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, dpi=110)


def _extent(city):
    ny, nx = city.top_z.shape
    c = city.cfg.cell_m
    return (0.0, nx * c, 0.0, ny * c)


def _clusters(ax, city):
    for row in city.clusters.itertuples(index=False):
        col = _COLOURS.get(row.type, "k")
        ax.add_patch(Circle((row.x_m, row.y_m), row.radius_m, fill=False, ec=col, ls="-", lw=1.4))
        ax.add_patch(Circle((row.x_m, row.y_m), SUPPORT_RADII * row.radius_m, fill=False, ec=col, ls=":", lw=0.8))
        # label at the top of the radius circle: co-centred clusters stay legible
        ax.annotate(f"{row.cluster}: {row.type}", (row.x_m, row.y_m + row.radius_m), color=col, fontsize=7, ha="center", va="center",
                    bbox={"fc": "white", "alpha": 0.7, "lw": 0})  # fmt: skip


def _base(ax, city):
    ax.plot(*city.base_m[:2], marker="*", ms=16, mfc="yellow", mec="k", ls="none", label="base")


def plot_heights(city, path) -> Path:
    """Top-down map of roof heights with cluster outlines (radius solid, support dotted) and the base."""
    fig, ax = plt.subplots(figsize=(8, 8 * city.top_z.shape[0] / city.top_z.shape[1] + 0.5))
    h = city.top_z * city.cfg.cell_m
    im = ax.imshow(np.ma.masked_equal(h, 0), origin="lower", extent=_extent(city), cmap="viridis", interpolation="nearest")
    ax.set_facecolor("0.92")
    fig.colorbar(im, ax=ax, shrink=0.8, label="roof height (voxelised), m")
    _clusters(ax, city)
    _base(ax, city)
    ax.set(xlabel="x (east), m", ylabel="y (north), m", title=f"{city.city_type} city, seed {city.seed}: "
           f"{len(city.buildings)} buildings")  # fmt: skip
    ax.set_xlim(*_extent(city)[:2])
    ax.set_ylim(*_extent(city)[2:])
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def plot_risk(city, risk, fires, path) -> Path:
    """Heat map of P_base (eq. 4) with the sampled fires (colour: fire height) and the base."""
    fig, ax = plt.subplots(figsize=(8, 8 * city.top_z.shape[0] / city.top_z.shape[1] + 0.5))
    im = ax.imshow(risk.p_base * 1e6, origin="lower", extent=_extent(city), cmap="inferno", interpolation="nearest")
    fig.colorbar(im, ax=ax, shrink=0.8, label="P_base (eq. 4), per km^2")
    c = city.cfg.cell_m
    if len(fires):
        sc = ax.scatter((fires["fire_x"] + 0.5) * c, (fires["fire_y"] + 0.5) * c, c=(fires["fire_z"] + 0.5) * c,
                        cmap="cool", s=36, marker="^", edgecolors="w", linewidths=0.6, label="fires")  # fmt: skip
        fig.colorbar(sc, ax=ax, shrink=0.8, label="fire height, m")
    _base(ax, city)
    ax.set(xlabel="x (east), m", ylabel="y (north), m", title=f"{city.city_type} city, seed {city.seed}: {len(fires)} fires")
    ax.set_xlim(*_extent(city)[:2])
    ax.set_ylim(*_extent(city)[2:])
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)
