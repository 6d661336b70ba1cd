"""The :class:`City` and :func:`build_city`: the seeded scenario stream.

Determinism: a scenario depends only on ``(city type,
seed)``. The root :class:`numpy.random.SeedSequence` is built from the seed and a
stable code of the city type (CRC-32 of its name, not Python's salted
``hash()``); it spawns two children, the first for the city and the second for
the fire stream, so changing fire settings never changes the city.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from uavfire.city.config import CityConfig, OSMCityConfig
from uavfire.city.layout import generate_buildings
from uavfire.city.table import COLUMNS, validate_buildings
from uavfire.city.voxel import footprint_voxels, grid_from_tops, voxelise_full
from uavfire.grid import VoxelGrid

#: children of the scenario SeedSequence
CITY_STREAM, FIRE_STREAM = 0, 1


def city_code(city_type: str) -> int:
    """A stable 32-bit code of the city type (the same in every process and version)."""
    return zlib.crc32(str(city_type).encode("utf-8"))


def scenario_seed(city_type: str, seed: int) -> np.random.SeedSequence:
    """The root SeedSequence of one scenario ``(city type, seed)``."""
    if int(seed) < 0:
        raise ValueError(f"seed={seed!r} is not allowed; must be >= 0")
    return np.random.SeedSequence([int(seed), city_code(city_type)])


def scenario_rng(city_type: str, seed: int, stream: int) -> np.random.Generator:
    """The Generator of one stream (:data:`CITY_STREAM` or :data:`FIRE_STREAM`)."""
    return np.random.default_rng(scenario_seed(city_type, seed).spawn(2)[stream])


@dataclass(eq=False)
class City:
    """A voxelised city and what the fire model and the planners need of it.

    Attributes
    ----------
    buildings : DataFrame
        The buildings table (:mod:`uavfire.city.table`).
    grid : VoxelGrid
        The planning grid: buildings 1; no-fly and out-of-band 2, except the
        take-off shaft above the base.
    base_voxel : tuple of int
        ``(x, y, 0)``, free, at ground level.
    base_m : ndarray
        World coordinates of the base voxel centre.
    cfg : CityConfig
    city_type : str
    seed : int or None
        None for a city imported from a table.
    clusters : DataFrame
        Per cluster: ``cluster, type, x_m, y_m, radius_m, lots, lam_m, k, h_min_m``.
    overlap : ndarray of bool
        Per building, whether it lies in a commercial-residential overlap.
    top_z : ndarray of int64, shape (ny, nx)
        Building voxels per ground column.
    footprints : dict of ndarray
        Per building voxel ranges ``ix0, ix1, iy0, iy1`` (half-open) and ``iz1``.
    """

    buildings: pd.DataFrame
    grid: VoxelGrid
    base_voxel: tuple
    base_m: np.ndarray
    cfg: CityConfig
    city_type: str
    seed: int | None
    clusters: pd.DataFrame
    overlap: np.ndarray
    top_z: np.ndarray
    footprints: dict = field(repr=False, default_factory=dict)

    @property
    def band_z(self) -> tuple[int, int]:
        """Inclusive voxel z range of the altitude band (eq. 11)."""
        return self.cfg.band_voxels()

    @property
    def band_m(self) -> tuple[float, float]:
        """``(H_min, H_max)`` in metres (eq. 11)."""
        return (self.cfg.band_min_m, self.cfg.band_max_m)

    def obstacle_grid(self) -> VoxelGrid:
        """Buildings and no-fly boxes only, without the band (for an approach below H_min)."""
        return grid_from_tops(self.top_z, self.cfg, band=False)[0]


def _assemble(buildings, cfg, city_type, seed, clusters, overlap, top=None) -> City:
    """Voxelise and wrap; ``top`` (column tops from polygons) replaces the boxes' columns."""
    if top is None:
        grid, base, top, fp = voxelise_full(buildings, cfg, validate=False)
    else:
        fp = footprint_voxels(buildings, cfg)  # the footprints' bounding boxes, for the fire model
        grid, base = grid_from_tops(top, cfg)
    return City(
        buildings=buildings,
        grid=grid,
        base_voxel=tuple(int(v) for v in base),
        base_m=grid.voxel_to_world(base),
        cfg=cfg,
        city_type=city_type,
        seed=seed,
        clusters=clusters,
        overlap=overlap,
        top_z=top,
        footprints=fp,
    )


def build_city(cfg: CityConfig, seed: int) -> City:
    """Generate and voxelise the Monte Carlo city of preset ``cfg`` for ``seed``.

    Notes
    -----
    Heights follow eq. 1 (corrected) and eq. 2 with Table 1; see
    :mod:`uavfire.city.layout`. The result depends only on ``(cfg, seed)`` and
    the random draws only on ``(cfg.name, seed)``. An :class:`OSMCityConfig`
    builds the real city of its source instead (:func:`osm_city`).
    """
    if not isinstance(cfg, CityConfig):
        raise TypeError(f"cfg must be a CityConfig; got {type(cfg).__name__}")
    if isinstance(cfg, OSMCityConfig):
        return osm_city(cfg, seed)
    rng = scenario_rng(cfg.name, seed, CITY_STREAM)
    cols, params, overlap = generate_buildings(cfg, rng)
    buildings = pd.DataFrame({c: cols[c] for c in COLUMNS})
    clusters = pd.DataFrame(params)
    clusters["type"] = clusters["type"].astype(str)
    return _assemble(buildings, cfg, cfg.name, int(seed), clusters, overlap)


def osm_city(cfg: OSMCityConfig, seed: int) -> City:
    """The real city of an OpenStreetMap source (:mod:`uavfire.city.osm`; docs/cities.md).

    The buildings do not depend on the seed; the fires drawn on them do, through
    ``(city type, seed)`` as for any city. ``City.cfg`` is the derived config (extent
    and origin filled in).
    """
    # imported here: only an OSM city needs the reader (and its geometry libraries); the
    # Monte Carlo cities' runs start faster without them (issue 12: cold start)
    from uavfire.city.osm import read_osm_city

    if int(seed) < 0:
        raise ValueError(f"seed={seed!r} is not allowed; must be >= 0")
    buildings, derived, top = read_osm_city(cfg)
    clusters = clusters_from_table(buildings, derived)
    overlap = np.zeros(len(buildings), dtype=bool)
    return _assemble(buildings, derived, derived.name, int(seed), clusters, overlap, top=top)


def clusters_from_table(buildings: pd.DataFrame, cfg: CityConfig) -> pd.DataFrame:
    """Cluster summary of an imported table: centroid, spread and majority type per cluster id.

    Used for N(x, y) (eq. 4) when a city comes from a table rather than a preset.
    """
    rows = []
    for cid, g in buildings.groupby("cluster", sort=True):
        x, y = g["x_m"].to_numpy(), g["y_m"].to_numpy()
        spread = float(np.sqrt(0.5 * (x.var() + y.var())))
        rows.append(
            {
                "cluster": int(cid),
                "type": str(g["type"].mode().iloc[0]),
                "x_m": float(x.mean()),
                "y_m": float(y.mean()),
                "radius_m": max(spread, cfg.lot_m),
                "lots": len(g),
                "lam_m": np.nan,
                "k": np.nan,
                "h_min_m": np.nan,
            }
        )
    return pd.DataFrame(rows)


def city_from_table(buildings: pd.DataFrame, cfg: CityConfig, city_type: str | None = None) -> City:
    """A :class:`City` from a buildings table (e.g. :func:`read_buildings`), voxelised by ``cfg``."""
    buildings = validate_buildings(buildings)
    clusters = clusters_from_table(buildings, cfg)
    overlap = np.zeros(len(buildings), dtype=bool)
    return _assemble(buildings, cfg, city_type or cfg.name, None, clusters, overlap)
