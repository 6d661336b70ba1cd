"""Monte Carlo city layout: block lattice, cluster lots, footprints and heights.

This module owns the lattice; :mod:`uavfire.city.config` calls :func:`lot_counts`
to refuse a cluster that cannot fit, so it imports nothing of the config (each
``cfg`` below is a :class:`uavfire.city.config.CityConfig`, read by attribute).

The city is a lattice of square blocks separated by streets (free corridors).
Each block is cut into square lots. Each cluster draws its number of lots
without replacement, with weight ``exp(-r^2 / (2 radius^2))`` (density falling off
from its centre), among the lots within ``SUPPORT_RADII`` radii. A lot drawn by
several clusters holds one building, owned by the cluster whose weight is largest
there; where a commercial and a residential cluster both drew the lot, the
building is taller (the overlap rule, paper section 2.3): its height is the
larger of one draw from each cluster's height distribution.

Heights (section 2.3):

- commercial: lognormal, ``ln h ~ Normal(mu=4.5, sigma=0.6)``, truncated to
  ``(0, h_max)`` (eq. 1 with mu and sigma in their intended places);
- residential: shifted Weibull (eq. 2), ``F(h) = 1 - exp(-((h - h_min)/lam)^k)``,
  truncated above at ``h_max`` (a negligible tail), with ``lam`` and ``k`` drawn
  per cluster uniformly in Table 1's +- ranges.

Both are sampled by inverse CDF, so one uniform per draw, vectorised.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

#: the standard normal of :func:`lognormal_truncated_ppf`
_STD_NORMAL = NormalDist()
#: Building types of the buildings table (its ``type`` column); the first is commercial.
BUILDING_TYPES = ("commercial", "highrise_residential", "single_storey", "villa")
#: A cluster's support: lots farther than this many radii from its centre are never drawn.
SUPPORT_RADII = 3.0

#: footprint edge as a fraction of the (sub)lot edge, ``(low, high)``, per type
FOOTPRINT_FRAC = {
    "commercial": (0.5, 0.9),  # 25-45 m towers on a 50 m lot
    "highrise_residential": (0.4, 0.7),  # 20-35 m slab or point block
    "single_storey": (0.4, 0.8),  # 10-20 m houses, 2 x 2 per lot
    "villa": (0.5, 0.8),  # 12.5-20 m villas, 2 x 2 per lot
}
#: houses per lot side: low-rise types split a lot into 2 x 2 plots
PLOTS_PER_SIDE = {"commercial": 1, "highrise_residential": 1, "single_storey": 2, "villa": 2}
#: the smallest gap kept between a footprint and its plot edge, metres
MIN_SETBACK_M = 2.5
#: positions and sizes are rounded to this (metres), so that a table written as
#: text and read back is bit-identical
ROUND_M = 0.01

TYPE_CODE = {t: i for i, t in enumerate(BUILDING_TYPES)}


def lots_per_axis(extent_m: float, block_m: float, street_m: float, lot_m: float) -> int:
    """Lots of the lattice along one axis (blocks times lots per block), without building it."""
    n_blocks = int(math.floor((extent_m - street_m) / (block_m + street_m) + 1e-9))
    return max(n_blocks, 0) * int(round(block_m / lot_m))


def _axis(extent_m: float, block_m: float, street_m: float, lot_m: float) -> np.ndarray:
    """Lot centres along one axis.

    The lattice ``street, block, street, ..., block, street`` is centred in the
    extent; any remainder is an open margin at both edges.
    """
    pitch = block_m + street_m
    n_blocks = int(math.floor((extent_m - street_m) / pitch + 1e-9))
    margin = 0.5 * (extent_m - (n_blocks * pitch + street_m))
    starts = margin + street_m + pitch * np.arange(n_blocks)
    n_lots = int(round(block_m / lot_m))
    return (starts[:, None] + lot_m * (np.arange(n_lots) + 0.5)[None, :]).ravel()


def lot_centres(cfg) -> tuple[np.ndarray, np.ndarray]:
    """Centres ``(x_m, y_m)`` of every lot of the block lattice, y-major order."""
    cx = _axis(cfg.width_m, cfg.block_m, cfg.street_m, cfg.lot_m)
    cy = _axis(cfg.depth_m, cfg.block_m, cfg.street_m, cfg.lot_m)
    yy, xx = np.meshgrid(cy, cx, indexing="ij")
    return xx.ravel(), yy.ravel()


def lot_counts(cfg) -> list[int]:
    """Per cluster, the number of lots within its support (the most it can build on)."""
    x, y = lot_centres(cfg)
    return [int(np.count_nonzero((x - c.x_m) ** 2 + (y - c.y_m) ** 2 <= (SUPPORT_RADII * c.radius_m) ** 2))
            for c in cfg.clusters]


# -- height distributions ---------------------------------------------------------


def lognormal_truncated_ppf(u, mu: float, sigma: float, h_max_m: float) -> np.ndarray:
    """Inverse CDF of the lognormal truncated to ``(0, h_max_m)``.

    Notes
    -----
    Eq. 1 as printed swaps the parameters (sigma = 4.5, mu = 0.6 gives a median of
    1.8 m and absurd tails); the intended ``ln h ~ N(4.5, 0.6)`` has median
    ``e^4.5 = 90 m``. ``u`` in [0, 1) maps to ``F^-1(u F(h_max))``.
    """
    u = np.asarray(u, dtype=np.float64)
    # the standard library's normal CDF and quantile (Wichura's AS241, within 1.1e-15
    # relative of scipy.special.ndtri): scipy.special costs a city's first build about
    # 0.2 s of import (docs/benchmarks.md, "The cold start"); erfc keeps the upper tail exact
    f_max = 0.5 * math.erfc(-(math.log(h_max_m) - mu) / sigma / math.sqrt(2.0))
    p = u * f_max
    # ndtri's values where inv_cdf refuses: 0 -> -inf (u = 0 draws the lower end, h = 0),
    # 1 -> +inf, outside [0, 1] or NaN -> NaN
    z = np.where(p == 0.0, -np.inf, np.where(p == 1.0, np.inf, np.nan))
    inner = (p > 0.0) & (p < 1.0)
    z[inner] = np.fromiter(map(_STD_NORMAL.inv_cdf, p[inner].tolist()), dtype=np.float64, count=int(inner.sum()))
    return np.exp(mu + sigma * z)


def weibull_shifted_ppf(u, lam_m, k, h_min_m, h_max_m: float) -> np.ndarray:
    """Inverse CDF of the shifted Weibull of eq. 2, truncated above at ``h_max_m``.

    Notes
    -----
    Eq. 2: ``F(h) = 1 - exp(-((h - h_min) / lam)^k)`` for ``h >= h_min``.
    """
    u = np.asarray(u, dtype=np.float64)
    lam_m = np.asarray(lam_m, dtype=np.float64)
    k = np.asarray(k, dtype=np.float64)
    h_min_m = np.asarray(h_min_m, dtype=np.float64)
    f_max = -np.expm1(-(np.maximum(h_max_m - h_min_m, 0.0) / lam_m) ** k)
    return h_min_m + lam_m * (-np.log1p(-u * f_max)) ** (1.0 / k)


def _heights(u, is_comm, mu, sigma, h_max_m, lam_m, k, h_min_m) -> np.ndarray:
    """Per-building inverse CDF: commercial rows lognormal, the others Weibull."""
    h = np.empty(len(u))
    if is_comm.any():
        h[is_comm] = lognormal_truncated_ppf(u[is_comm], mu, sigma, h_max_m)
    res = ~is_comm
    if res.any():
        h[res] = weibull_shifted_ppf(u[res], lam_m[res], k[res], h_min_m[res], h_max_m)
    return h


# -- the layout ------------------------------------------------------------------------


def cluster_params(cfg, rng: np.random.Generator) -> dict:
    """Per-cluster parameters; Table 1's lam and k drawn uniformly in their ranges.

    Two uniforms are drawn for every cluster (commercial ones too), so a cluster's
    draws do not depend on the types of the clusters before it.
    """
    n = len(cfg.clusters)
    u = rng.random((n, 2))
    lam = np.full(n, np.nan)
    k = np.full(n, np.nan)
    h_min = np.zeros(n)
    for i, c in enumerate(cfg.clusters):
        if c.type != "commercial":
            r = cfg.residential[c.type]
            lam[i] = r.lam_m + r.lam_pm_m * (2.0 * u[i, 0] - 1.0)
            k[i] = r.k + r.k_pm * (2.0 * u[i, 1] - 1.0)
            h_min[i] = r.h_min_m
    return {
        "cluster": np.arange(n, dtype=np.int64),
        "type": np.array([c.type for c in cfg.clusters], dtype=object),
        "x_m": np.array([c.x_m for c in cfg.clusters], dtype=np.float64),
        "y_m": np.array([c.y_m for c in cfg.clusters], dtype=np.float64),
        "radius_m": np.array([c.radius_m for c in cfg.clusters], dtype=np.float64),
        "lots": np.array([c.lots for c in cfg.clusters], dtype=np.int64),
        "lam_m": lam,
        "k": k,
        "h_min_m": h_min,
    }


def draw_lots(cfg, params: dict, lot_x, lot_y, rng: np.random.Generator):
    """Each cluster draws its lots; returns ``(claims, weight)``, both (n_clusters, n_lots).

    Weighted sampling without replacement by the Gumbel top-k trick: the ``n``
    largest ``log w + Gumbel`` keys are a draw of ``n`` items without replacement
    with probabilities proportional to ``w`` at each step (Efraimidis-Spirakis).
    One Gumbel per lot and cluster is drawn whatever the cluster's size, so the
    stream of draws depends only on the lattice.
    """
    n_c, n_l = len(cfg.clusters), len(lot_x)
    r2 = (lot_x[None, :] - params["x_m"][:, None]) ** 2 + (lot_y[None, :] - params["y_m"][:, None]) ** 2
    log_w = -r2 / (2.0 * params["radius_m"][:, None] ** 2)
    support = r2 <= (SUPPORT_RADII * params["radius_m"][:, None]) ** 2
    keys = np.where(support, log_w + rng.gumbel(size=(n_c, n_l)), -np.inf)
    claims = np.zeros((n_c, n_l), dtype=bool)
    for i in range(n_c):
        n = int(params["lots"][i])
        top = np.argpartition(-keys[i], n - 1)[:n]
        claims[i, top] = True
    return claims, np.exp(log_w)


def generate_buildings(cfg, rng: np.random.Generator):
    """Monte Carlo buildings of a city preset.

    Returns
    -------
    columns : dict of ndarray
        The buildings table columns (see :mod:`uavfire.city.table`).
    params : dict of ndarray
        Per-cluster parameters (centre, radius, lots, drawn lam and k, h_min).
    overlap : ndarray of bool
        Per building, whether its lot lies in a commercial-residential overlap
        (its height is the larger of two draws).

    Notes
    -----
    Heights follow eq. 1 (commercial, corrected) and eq. 2 (residential, Table 1).
    """
    params = cluster_params(cfg, rng)
    lot_x, lot_y = lot_centres(cfg)
    claims, weight = draw_lots(cfg, params, lot_x, lot_y, rng)
    is_comm_c = params["type"] == "commercial"

    claimed = claims.any(axis=0)
    lots = np.flatnonzero(claimed)
    # owner: the cluster with the largest expected lot density at the lot,
    # n / (2 pi r^2) * kernel, so that a wide, sparse cluster does not take over
    # the middle of a compact core it overlaps
    intensity = params["lots"][:, None] / (2.0 * np.pi * params["radius_m"][:, None] ** 2)
    w = np.where(claims[:, lots], intensity * weight[:, lots], -1.0)
    owner = np.argmax(w, axis=0)  # ties: the earlier cluster
    owner_comm = is_comm_c[owner]
    comm_w = np.where(is_comm_c[:, None], w, -1.0)
    res_w = np.where(~is_comm_c[:, None], w, -1.0)
    overlap_lot = (comm_w.max(axis=0) > 0) & (res_w.max(axis=0) > 0)
    # the strongest claimant of the other kind: its distribution gives the second draw
    other = np.where(owner_comm, np.argmax(res_w, axis=0), np.argmax(comm_w, axis=0))

    # expand house lots into 2 x 2 plots
    plots = np.array([PLOTS_PER_SIDE[t] for t in params["type"]])[owner]
    n_per_lot = plots**2
    b_lot = np.repeat(np.arange(len(lots)), n_per_lot)
    first = np.repeat(np.cumsum(n_per_lot) - n_per_lot, n_per_lot)
    j = np.arange(len(b_lot)) - first  # plot index within its lot
    p = plots[b_lot]
    plot_m = cfg.lot_m / p
    px = lot_x[lots][b_lot] - 0.5 * cfg.lot_m + plot_m * (j % p + 0.5)
    py = lot_y[lots][b_lot] - 0.5 * cfg.lot_m + plot_m * (j // p + 0.5)
    b_owner = owner[b_lot]
    b_other = other[b_lot]
    b_overlap = overlap_lot[b_lot]

    n = len(b_lot)
    u = rng.random((n, 6))
    types = params["type"][b_owner]
    lo = np.array([FOOTPRINT_FRAC[t][0] for t in BUILDING_TYPES])
    hi = np.array([FOOTPRINT_FRAC[t][1] for t in BUILDING_TYPES])
    tc = np.array([TYPE_CODE[t] for t in types], dtype=np.int64)
    max_edge = plot_m - 2.0 * MIN_SETBACK_M
    width = np.minimum((lo[tc] + (hi[tc] - lo[tc]) * u[:, 0]) * plot_m, max_edge)
    depth = np.minimum((lo[tc] + (hi[tc] - lo[tc]) * u[:, 1]) * plot_m, max_edge)
    # jitter the footprint inside its plot, keeping the minimum setback
    x = px + (u[:, 2] - 0.5) * (max_edge - width)
    y = py + (u[:, 3] - 0.5) * (max_edge - depth)

    def draw(cluster, uu):
        comm = is_comm_c[cluster]
        return _heights(
            uu, comm, cfg.commercial_mu, cfg.commercial_sigma, cfg.h_max_m,
            params["lam_m"][cluster], params["k"][cluster], params["h_min_m"][cluster],
        )  # fmt: skip

    h = draw(b_owner, u[:, 4])
    cluster = b_owner.copy()
    if b_overlap.any():
        # overlap rule: one draw from each kind; the taller building is built,
        # with its own type and cluster (a mixed-use plot gets the taller of a
        # tower and a housing block, never a 150 m "single-storey house")
        idx = np.flatnonzero(b_overlap)
        h2 = draw(b_other[idx], u[idx, 5])
        win = h2 > h[idx]
        h[idx[win]] = h2[win]
        cluster[idx[win]] = b_other[idx[win]]
    types = params["type"][cluster]

    q = 1.0 / ROUND_M
    columns = {
        "id": np.arange(n, dtype=np.int64),
        "x_m": np.round(x * q) / q,
        "y_m": np.round(y * q) / q,
        "width_m": np.round(width * q) / q,
        "depth_m": np.round(depth * q) / q,
        "height_m": np.maximum(np.round(h * q) / q, ROUND_M),
        "type": types.astype(str),
        "cluster": cluster.astype(np.int64),
    }
    return columns, params, b_overlap
