"""Voxelisation of a buildings table into the planning grid, and the take-off base.

Rules (docs/model.md "City model"):

- A voxel is a building voxel (1) when its cube intersects a building's box
  (conservative: a UAV at a free voxel centre is never inside a building).
- Free voxels whose centre lies below ``H_min`` or above ``H_max`` (eq. 11), or
  inside a no-fly box, are 2. Building voxels stay 1 wherever they are, so the
  clearance check (eq. 12) sees every building.
- The base is the building-free, no-fly-free ground column nearest to the
  requested take-off point. Its column below the band (the take-off shaft) is
  left free, so a flight climbs vertically from the base voxel ``(bx, by, 0)``
  into the band and returns the same way. Nothing else below the band is free.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import shapely

from uavfire._numba import njit
from uavfire.city.config import CityConfig
from uavfire.city.table import TableError, validate_buildings
from uavfire.errors import ConfigError
from uavfire.grid import BUILDING, FREE, NO_FLY, VoxelGrid

_EPS = 1e-9


@njit
def _paint_tops(top, nx, ix0, ix1, iy0, iy1, iz1):
    """Per ground cell, the number of building voxels in its column (max over buildings)."""
    for b in range(ix0.shape[0]):
        h = iz1[b]
        for y in range(iy0[b], iy1[b]):
            row = y * nx
            for x in range(ix0[b], ix1[b]):
                if top[row + x] < h:
                    top[row + x] = h


@njit
def _fill_occupancy(occ, top, nxy, nz, z_lo, z_hi, band):
    """Occupancy from the column tops: 1 below the top, else 2 outside the band, else 0.

    One contiguous pass over the grid (z outer), so the cost is that of writing it.
    """
    for z in range(nz):
        out = band and (z < z_lo or z > z_hi)
        empty = NO_FLY if out else FREE
        base = z * nxy
        for i in range(nxy):
            occ[base + i] = BUILDING if z < top[i] else empty


def footprint_voxels(buildings: pd.DataFrame, cfg: CityConfig) -> dict:
    """Voxel ranges of each building: ``ix0, ix1, iy0, iy1`` (half-open) and ``iz1``.

    Raises
    ------
    TableError
        When a building reaches outside the city area or above the grid top.
    """
    c = cfg.cell_m
    x = buildings["x_m"].to_numpy(np.float64)
    y = buildings["y_m"].to_numpy(np.float64)
    hw = 0.5 * buildings["width_m"].to_numpy(np.float64)
    hd = 0.5 * buildings["depth_m"].to_numpy(np.float64)
    h = buildings["height_m"].to_numpy(np.float64)
    ids = buildings["id"].to_numpy()
    for name, bad, what in (
        ("x_m", (x - hw < -_EPS) | (x + hw > cfg.width_m + _EPS), f"footprint outside 0..width_m={cfg.width_m}"),
        ("y_m", (y - hd < -_EPS) | (y + hd > cfg.depth_m + _EPS), f"footprint outside 0..depth_m={cfg.depth_m}"),
        ("height_m", h > cfg.height_m + _EPS, f"taller than the grid top height_m={cfg.height_m}"),
    ):
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise TableError(f"buildings table: column {name!r} value {buildings[name].iloc[i]!r} (id={ids[i]!r}): {what}")
    nz, ny, nx = cfg.shape
    # conservative rounding with a tolerance, so an edge exactly on a cell face
    # does not spill into the next cell through floating-point noise
    return {
        "ix0": np.clip(np.floor((x - hw) / c + _EPS), 0, nx).astype(np.int64),
        "ix1": np.clip(np.ceil((x + hw) / c - _EPS), 0, nx).astype(np.int64),
        "iy0": np.clip(np.floor((y - hd) / c + _EPS), 0, ny).astype(np.int64),
        "iy1": np.clip(np.ceil((y + hd) / c - _EPS), 0, ny).astype(np.int64),
        "iz1": np.clip(np.ceil(h / c - _EPS), 1, nz).astype(np.int64),
    }


def column_tops(buildings: pd.DataFrame, cfg: CityConfig, fp: dict | None = None) -> np.ndarray:
    """Building voxels per ground column, shape (ny, nx), int64 (0 = open ground)."""
    fp = footprint_voxels(buildings, cfg) if fp is None else fp
    _, ny, nx = cfg.shape
    top = np.zeros(ny * nx, dtype=np.int64)
    _paint_tops(top, nx, fp["ix0"], fp["ix1"], fp["iy0"], fp["iy1"], fp["iz1"])
    return top.reshape(ny, nx)


def _no_fly_slices(cfg: CityConfig):
    """Voxel index slices ``(z, y, x)`` of the voxels whose centre lies in each no-fly box."""
    c = cfg.cell_m
    nz, ny, nx = cfg.shape

    def rng(lo, hi, n):
        # centres (i + 0.5) c in [lo, hi]
        i0 = max(0, int(math.ceil(lo / c - 0.5 - _EPS)))
        i1 = min(n, int(math.floor(hi / c - 0.5 + _EPS)) + 1)
        return slice(i0, max(i0, i1))

    return [(rng(b.z0_m, b.z1_m, nz), rng(b.y0_m, b.y1_m, ny), rng(b.x0_m, b.x1_m, nx)) for b in cfg.no_fly]


#: the widest square window (cells) whose offsets :func:`near_buildings` ORs in; a wider one
#: (a clearance over about 150 m on 5 m cells) asks scipy for the distance transform
_MAX_NEAR_WINDOW = 65


def near_buildings(built: np.ndarray, cell_m: float, clearance_m: float) -> np.ndarray:
    """Columns whose centre may come nearer than ``clearance_m`` to a built column's footprint.

    The horizontal distance from a column's centre to a built column's footprint is at
    least their centre distance minus half a cell diagonal, so column ``(y, x)`` is near
    when a built column at offset ``(dy, dx)`` has ``hypot(dx, dy) cell_m - cell_m
    sqrt(1/2) < clearance_m``: the rule ``distance_transform_edt(~built) cell_m - cell_m
    sqrt(1/2) < clearance_m``, the same float operations on the same distances, so the
    same columns (the base keeps eq. 12's clearance on take-off).

    Notes
    -----
    The window's offsets are ORed in (45 at the default 15 m on 5 m cells), which keeps
    scipy.ndimage, 0.1-0.2 s of import, off a run's path to its first plan
    (docs/benchmarks.md, "The cold start"); a window wider than ``_MAX_NEAR_WINDOW``
    cells uses the distance transform itself.
    """
    built = np.asarray(built, dtype=bool)
    s = cell_m * math.sqrt(0.5)
    r = int(math.ceil(clearance_m / cell_m + math.sqrt(0.5))) + 1  # every offset that can be near
    if 2 * r + 1 > _MAX_NEAR_WINDOW:
        from scipy import ndimage

        return ndimage.distance_transform_edt(~built) * cell_m - s < clearance_m
    offsets = [(dy, dx) for dy in range(-r, r + 1) for dx in range(-r, r + 1)
               if math.sqrt(float(dx * dx + dy * dy)) * cell_m - s < clearance_m]
    ny, nx = built.shape
    near = np.zeros_like(built)
    for dy, dx in offsets:
        if abs(dy) >= ny or abs(dx) >= nx:
            continue
        # near[y, x] |= built[y + dy, x + dx] wherever both are on the map
        near[max(0, -dy):ny - max(0, dy), max(0, -dx):nx - max(0, dx)] |= \
            built[max(0, dy):ny + min(0, dy), max(0, dx):nx + min(0, dx)]
    return near


def locate_base(top: np.ndarray, cfg: CityConfig) -> tuple[int, int, int]:
    """The base voxel ``(x, y, 0)``: the open ground column nearest the requested point.

    The requested point is ``base_xy_m``, else the grid origin (``base: origin``) or the
    city centre (``base: centre``).

    A column qualifies when it holds no building and no no-fly voxel from the
    ground up to the band's lowest layer, so the take-off shaft is clear, and
    lies at least ``base_clearance_m`` horizontally from every building. Ties go
    to the lowest flat index, so the choice depends only on the grid.
    """
    z_lo, _ = cfg.band_voxels()
    ok = top == 0
    for sz, sy, sx in _no_fly_slices(cfg):
        if sz.start <= z_lo and sz.stop > 0:
            ok[sy, sx] = False
    if cfg.base_clearance_m > 0 and (top > 0).any():
        ok &= ~near_buildings(top > 0, cfg.cell_m, cfg.base_clearance_m)
    if not ok.any():
        # found only once the city is built, but still an input error naming the key
        raise ConfigError(
            f"city.base_clearance_m={cfg.base_clearance_m!r} is not allowed for this city: no open ground column "
            "for the base (every column holds a building or a no-fly box, or is nearer to one); give a smaller "
            "clearance, fewer lots or a base_xy_m in open ground")
    if cfg.base_xy_m is not None:
        bx_m, by_m = cfg.base_xy_m
    elif cfg.base == "origin":  # the paper's take-off point: the grid origin (x0, y0) (section 3.2.1)
        bx_m, by_m = 0.0, 0.0
    else:
        bx_m, by_m = 0.5 * cfg.width_m, 0.5 * cfg.depth_m
    ny, nx = top.shape
    cx = (np.arange(nx) + 0.5) * cfg.cell_m - bx_m
    cy = (np.arange(ny) + 0.5) * cfg.cell_m - by_m
    d2 = cy[:, None] ** 2 + cx[None, :] ** 2
    d2[~ok] = np.inf
    i = int(np.argmin(d2))
    return (i % nx, i // nx, 0)


def voxelise_full(buildings: pd.DataFrame, cfg: CityConfig, band: bool = True, validate: bool = True):
    """Voxelise and locate the base; returns ``(grid, base_voxel, top, footprints)``.

    See :func:`voxelise` for the rules.
    """
    if validate:
        buildings = validate_buildings(buildings)
    fp = footprint_voxels(buildings, cfg)
    top = column_tops(buildings, cfg, fp)
    grid, base = grid_from_tops(top, cfg, band)
    return grid, base, top, fp


def grid_from_tops(top: np.ndarray, cfg: CityConfig, band: bool = True):
    """The planning grid and base from column tops (the one path after any footprint rule).

    ``top`` (ny, nx) holds the building voxels per ground column, from boxes
    (:func:`column_tops`) or polygons (:func:`polygon_tops`). Returns
    ``(grid, base_voxel)``; see :func:`voxelise` for the rules.
    """
    base = locate_base(top, cfg)
    nz, ny, nx = cfg.shape
    z_lo, z_hi = cfg.band_voxels()
    occ = np.empty(nz * ny * nx, dtype=np.uint8)
    _fill_occupancy(occ, top.reshape(-1), nx * ny, nz, z_lo, z_hi, bool(band))
    occ = occ.reshape(nz, ny, nx)
    for s in _no_fly_slices(cfg):
        sub = occ[s]
        sub[sub == FREE] = NO_FLY
    if band:
        bx, by, _ = base
        occ[:z_lo, by, bx] = FREE  # the take-off shaft (open ground, no no-fly: see locate_base)
    return VoxelGrid(occ, cfg.cell_m, (0.0, 0.0, 0.0)), base


def polygon_cells(polygon, cfg: CityConfig) -> tuple[np.ndarray, np.ndarray]:
    """Ground cells ``(ix, iy)`` a footprint polygon touches (world metres, shapely).

    A cell is touched when its square shares interior with the polygon: the
    rule of :func:`footprint_voxels` for boxes (every voxel a footprint reaches
    is blocked), so a polygon that is a box gives the same cells, and an edge
    lying exactly on a cell face does not spill into the next cell.
    """
    c = cfg.cell_m
    _, ny, nx = cfg.shape
    x0, y0, x1, y1 = polygon.bounds
    ix0, iy0 = max(0, int(math.floor(x0 / c + _EPS))), max(0, int(math.floor(y0 / c + _EPS)))
    ix1, iy1 = min(nx, int(math.ceil(x1 / c - _EPS))), min(ny, int(math.ceil(y1 / c - _EPS)))
    if ix1 <= ix0 or iy1 <= iy0:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    iy, ix = np.mgrid[iy0:iy1, ix0:ix1]
    ix, iy = ix.ravel(), iy.ravel()
    cells = shapely.box(ix * c, iy * c, (ix + 1) * c, (iy + 1) * c)
    shapely.prepare(polygon)
    # interiors meet: intersects, and not merely touching along an edge or at a corner
    hit = shapely.intersects(polygon, cells) & ~shapely.touches(polygon, cells)
    return ix[hit].astype(np.int64), iy[hit].astype(np.int64)


def polygon_tops(polygons, heights_m: np.ndarray, cfg: CityConfig) -> np.ndarray:
    """Building voxels per ground column, shape (ny, nx), from footprint polygons.

    Each polygon (world metres) blocks every cell it touches (:func:`polygon_cells`)
    up to ``ceil(height / cell_m)`` voxels, at least one; overlapping
    footprints keep the taller column. The box path's counterpart
    (:func:`column_tops`); :func:`grid_from_tops` takes either.
    """
    c = cfg.cell_m
    nz, ny, nx = cfg.shape
    top = np.zeros((ny, nx), dtype=np.int64)
    iz1 = np.clip(np.ceil(np.asarray(heights_m, np.float64) / c - _EPS), 1, nz).astype(np.int64)
    for poly, h in zip(polygons, iz1):
        ix, iy = polygon_cells(poly, cfg)
        np.maximum.at(top, (iy, ix), h)
    return top


def voxelise(buildings: pd.DataFrame, cfg: CityConfig, band: bool = True) -> VoxelGrid:
    """Voxelise a buildings table at ``cfg.cell_m`` into the planning grid.

    Parameters
    ----------
    buildings : DataFrame
        A buildings table (:mod:`uavfire.city.table`); validated first.
    cfg : CityConfig
        Extent, cell size, altitude band, no-fly boxes and requested base point.
    band : bool
        If True (the planning grid), free voxels outside the altitude band are 2
        except the take-off shaft above the base. If False, only buildings (1) and
        no-fly boxes (2) are marked: the obstacle grid, e.g. for pictures or for
        an approach that leaves the band.

    Returns
    -------
    VoxelGrid
        Origin at the city's south-west ground corner.

    Notes
    -----
    Eq. 11 (altitude band) and the no-fly zones of section 2.2 are marked 2.
    """
    return voxelise_full(buildings, cfg, band=band)[0]
