"""Urban fire risk (paper section 3.1): B, N, P_base (eq. 4), f_h (eq. 5), P_ign (eq. 3).

All fields live on the city's ground cells (``ny x nx`` at ``cell_m``):

- ``B(x, y)``: building density, the built fraction of ground in a square window
  of half-width ``density_radius_m`` (the voxelised footprints, so it agrees with
  the grid);
- ``N(x, y)``: population density, a sum of the clusters' Gaussian kernels
  weighted by ``population_weight[type]`` and normalised to a maximum of 1;
- ``P_base = (alpha B + beta N) / integral(alpha B + beta N)`` (eq. 4), a
  density per square metre that integrates to 1 over the city;
- ``P_ign(x, y, z) = P_base(x, y) f_h(z)`` (eq. 3) on rescue-suitable buildings, per
  fire class (section 3.1): commercial high-rises on floors above ladder reach, dense
  residential buildings on any floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavfire._numba import njit
from uavfire.errors import ConfigError
from uavfire.fire.config import FIRE_CLASSES, FireConfig

#: ``RiskMap.fire_class`` of a building that is in no fire class
NO_CLASS = -1
COMMERCIAL_HIGHRISE, DENSE_RESIDENTIAL = range(len(FIRE_CLASSES))


def f_h(z_m) -> np.ndarray:
    """Height adjustment of eq. 5.

    ``exp(-(z - 100)^2 / 200)`` for ``z >= 80`` m and ``1 / (1 + 0.2 (z - 15)^2)``
    for ``z < 80`` m. The printed third case ("1; others") is reached by no real
    ``z``; it is kept for non-finite input.

    Notes
    -----
    Eq. 5, evaluated at voxel-centre heights in metres.
    """
    z = np.asarray(z_m, dtype=np.float64)
    hi = np.exp(-((z - 100.0) ** 2) / 200.0)
    lo = 1.0 / (1.0 + 0.2 * (z - 15.0) ** 2)
    return np.where(z >= 80.0, hi, np.where(z < 80.0, lo, 1.0))


@dataclass(frozen=True)
class RiskMap:
    """The fire risk fields of a city.

    Attributes
    ----------
    B, N : ndarray of float64, shape (ny, nx)
        Building and population density, each in [0, 1].
    p_base : ndarray of float64, shape (ny, nx)
        Eq. 4, per square metre (sums to 1 / cell_area over the cells).
    suitable : ndarray of bool, (n_buildings,)
        Rescue-suitable buildings (commercial above the height threshold, or
        residential where B >= ``dense_min_b``).
    fire_class : ndarray of int8, (n_buildings,)
        Index into :data:`~uavfire.fire.config.FIRE_CLASSES` of each suitable
        building, :data:`NO_CLASS` for the others.
    mass : ndarray of float64, (n_buildings,)
        Integral of P_base over each building's footprint cells.
    b_at : ndarray of float64, (n_buildings,)
        B at each building's centre cell.
    cell_m : float
    """

    B: np.ndarray
    N: np.ndarray
    p_base: np.ndarray
    suitable: np.ndarray
    mass: np.ndarray
    b_at: np.ndarray
    cell_m: float
    fire_class: np.ndarray
    #: ladder-truck reach: a commercial high-rise fire burns on a floor at least this high (m)
    ladder_m: float = 80.0
    #: a dense-residential fire burns at most this far below the band (its goal's farthest stand-off, m)
    reach_m: float = 30.0


def building_density(top_z: np.ndarray, cell_m: float, radius_m: float) -> np.ndarray:
    """B(x, y): built fraction of the ground within a square window (eq. 4's B).

    Outside the city counts as unbuilt, so B falls off at the edge as it would
    over open land.
    """
    r = max(1, int(round(radius_m / cell_m)))
    ny, nx = np.shape(top_z)
    built = np.ascontiguousarray(np.asarray(top_z).reshape(-1) > 0, dtype=np.uint8)
    out = np.empty(ny * nx, dtype=np.float64)
    _window_mean_kernel(built, ny, nx, r, out)
    return out.reshape(ny, nx)


@njit
def _window_mean_kernel(built, ny, nx, r, out):
    """``out[y, x]``: the built cells of the ``(2r + 1)^2`` window centred there, over its area.

    Flat row-major ``built`` (0/1) and ``out``. Two running integer sums, along rows then along
    columns, so every count is exact (scipy.ndimage.uniform_filter's mode="constant" mean, without
    its +-1e-16 running-sum noise, and without its 0.1-0.2 s of import on the path to a run's first
    plan: docs/benchmarks.md, "The cold start").
    """
    rows = np.empty(ny * nx, dtype=np.int32)
    for y in range(ny):
        base = y * nx
        acc = 0
        for x in range(min(r, nx)):  # the window of x = 0 without its right edge
            acc += built[base + x]
        for x in range(nx):
            if x + r < nx:
                acc += built[base + x + r]
            if x - r - 1 >= 0:
                acc -= built[base + x - r - 1]
            rows[base + x] = acc
    area = float((2 * r + 1) * (2 * r + 1))
    col = np.zeros(nx, dtype=np.int64)
    for y in range(min(r, ny)):
        for x in range(nx):
            col[x] += rows[y * nx + x]
    for y in range(ny):
        if y + r < ny:
            for x in range(nx):
                col[x] += rows[(y + r) * nx + x]
        if y - r - 1 >= 0:
            for x in range(nx):
                col[x] -= rows[(y - r - 1) * nx + x]
        for x in range(nx):
            out[y * nx + x] = col[x] / area


def population_density(clusters, weights: dict, shape, cell_m: float) -> np.ndarray:
    """N(x, y): cluster kernels weighted by type, normalised to a maximum of 1 (eq. 4's N).

    Each Gaussian kernel is separable, so a cluster costs one outer product.
    """
    ny, nx = shape
    xc = (np.arange(nx) + 0.5) * cell_m
    yc = (np.arange(ny) + 0.5) * cell_m
    n = np.zeros(shape)
    for row in clusters.itertuples(index=False):
        w = float(weights.get(row.type, 0.0))
        if w <= 0:
            continue
        s2 = 2.0 * row.radius_m**2
        n += w * np.outer(np.exp(-((yc - row.y_m) ** 2) / s2), np.exp(-((xc - row.x_m) ** 2) / s2))
    peak = n.max() if n.size else 0.0
    return n / peak if peak > 0 else n


def _box_sums(field: np.ndarray, fp: dict) -> np.ndarray:
    """Sum of ``field`` over each footprint box, by a summed-area table."""
    s = np.zeros((field.shape[0] + 1, field.shape[1] + 1))
    s[1:, 1:] = field.cumsum(axis=0).cumsum(axis=1)
    y0, y1, x0, x1 = fp["iy0"], fp["iy1"], fp["ix0"], fp["ix1"]
    return s[y1, x1] - s[y0, x1] - s[y1, x0] + s[y0, x0]


def risk_map(city, cfg: FireConfig) -> RiskMap:
    """B, N, P_base (eq. 4) and the rescue-suitable buildings of ``city``.

    Notes
    -----
    Eq. 4: ``P_base = (alpha B + beta N) / integral_Omega (alpha B + beta N)``,
    the integral taken as a sum over the ground cells times the cell area.
    """
    c = float(city.cfg.cell_m)
    B = building_density(city.top_z, c, cfg.density_radius_m)
    N = population_density(city.clusters, dict(cfg.population_weight), city.top_z.shape, c)
    raw = cfg.alpha * B + cfg.beta * N
    total = raw.sum() * c * c
    if not total > 0:
        raise ConfigError(
            f"fire.alpha/beta=({cfg.alpha}, {cfg.beta}) is not allowed for this city: alpha*B + beta*N is zero "
            "everywhere, so eq. 4 cannot be normalised; give a weight > 0 to a density that is not zero"
        )
    p_base = raw / total
    fp = city.footprints
    mass = _box_sums(p_base, fp) * c * c
    b = city.buildings
    cx = np.clip((b["x_m"].to_numpy() / c).astype(np.int64), 0, B.shape[1] - 1)
    cy = np.clip((b["y_m"].to_numpy() / c).astype(np.int64), 0, B.shape[0] - 1)
    b_at = B[cy, cx]
    types = b["type"].to_numpy()
    comm = (types == "commercial") & (b["height_m"].to_numpy() > cfg.commercial_min_height_m)
    dense = (types != "commercial") & (b_at >= cfg.dense_min_b)
    fire_class = np.full(len(b), NO_CLASS, dtype=np.int8)
    fire_class[comm] = COMMERCIAL_HIGHRISE
    fire_class[dense] = DENSE_RESIDENTIAL
    return RiskMap(B=B, N=N, p_base=p_base, suitable=comm | dense, mass=mass, b_at=b_at, cell_m=c,
                   fire_class=fire_class, ladder_m=float(cfg.commercial_min_height_m),
                   reach_m=float(cfg.residential_max_standoff_m))


def ignition_weights(city, risk: RiskMap):
    """P_ign over (suitable building, level) pairs (eq. 3), unnormalised.

    Returns ``(bidx, levels, W)``: building row indices, the z voxel indices from
    the ground to the band's top and ``W[i, j] = mass[bidx[i]] * f_h(z_j)`` where
    level ``j`` can burn, else zero. A level can burn when it is below the
    building's roof and, for a commercial high-rise fire, inside the band with its
    centre at least ``ladder_m`` high (the floors a ladder truck cannot reach, the
    reason section 3.1 gives for calling UAVs), so such a fire's facade stand-off is
    in the band. A dense-residential fire may burn on any floor down to ``reach_m``
    below the band's lowest layer (so some goal in the band can be near enough): its
    UAV goal is then in the street or above the roof (:mod:`uavfire.fire.events`).
    """
    z_lo, z_hi = city.band_z
    levels = np.arange(0, z_hi + 1)
    z_m = city.grid.origin_m[2] + (levels + 0.5) * city.cfg.cell_m
    bidx = np.flatnonzero(risk.suitable)
    iz1 = city.footprints["iz1"][bidx]
    inside = levels[None, :] < iz1[:, None]
    comm = (risk.fire_class[bidx] == COMMERCIAL_HIGHRISE)[:, None]
    high = ((levels >= z_lo) & (z_m >= risk.ladder_m))[None, :]
    reach = (levels >= z_lo - int(math.floor(risk.reach_m / city.cfg.cell_m + 1e-9)))[None, :]
    inside &= np.where(comm, high, reach)
    W = np.where(inside, risk.mass[bidx, None] * f_h(z_m)[None, :], 0.0)
    return bidx, levels, W
