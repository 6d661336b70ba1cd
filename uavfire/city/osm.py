"""Real cities: OpenStreetMap building footprints as a buildings table and grid (docs/cities.md).

``city=osm city.source=SOURCE`` reads footprints from an ``.osm.pbf`` extract
(pyrosm, the ``osm`` extra), a GeoJSON FeatureCollection (WGS84 lon/lat, as
overpass-turbo or ``ogr2ogr`` write it), or ``helsinki``: the extract of central
Helsinki that pyrosm ships. The result is what a Monte Carlo city is: a buildings
table (:mod:`uavfire.city.table`) and column tops that :func:`grid_from_tops`
turns into the same planning grid, so the fire model (eq. 3-5) and every planner
run on it unchanged.

- **Frame.** The footprints are projected into the city's local frame
  (:class:`uavfire.geo.GeoFrame`); the grid's south-west corner, ``margin_m`` beyond
  the footprints (or the corner of ``bbox_deg``), becomes the origin.
- **Footprints.** Each polygon blocks every ground cell it touches
  (:func:`uavfire.city.voxel.polygon_cells`); the table's rectangle columns hold its
  bounding box, and ``footprint_wkt`` the polygon itself.
- **Heights** (:data:`HEIGHT_SOURCES`): the ``height`` tag (metres, or feet when
  marked), else ``building:levels`` x ``storey_m``, else ``default_height_m``, a
  guess; ``height_source`` records which, and :func:`height_guesses` counts them.
- **Types**: :func:`building_type` maps OSM's ``building`` tag onto the model's four
  (table in docs/cities.md). ``cluster`` is the type's index, so N(x, y) (eq. 4) has
  one population kernel per type, at its buildings' centroid.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import shapely
from shapely.geometry import shape

from uavfire.city.config import HELSINKI, OSMCityConfig, check_source_file, source_format
from uavfire.city.layout import BUILDING_TYPES
from uavfire.city.table import COLUMNS, validate_buildings
from uavfire.city.voxel import polygon_tops
from uavfire.errors import ConfigError, check
from uavfire.geo import GeoFrame

try:  # the osm extra: only .osm.pbf sources need it
    import pyrosm
except ImportError:  # pragma: no cover - exercised only without the extra
    pyrosm = None
# pyrosm logs every read at INFO; a run's log is for the run
logging.getLogger("pyrosm").setLevel(logging.WARNING)

#: extra columns of an OSM city's buildings table (after :data:`uavfire.city.table.COLUMNS`)
EXTRA_COLUMNS = ["osm_id", "height_source", "footprint_wkt"]
#: where a building's height came from
HEIGHT_SOURCES = ("height", "levels", "default")
#: residential types (Table 1 by height); apartments at least this tall are high-rise
HIGHRISE_MIN_M = 12.0
#: OSM ``building`` values of detached houses: the model's villa districts
VILLA_TAGS = frozenset({"villa", "house", "detached", "semidetached_house"})
#: OSM values of small, low structures: the model's single-storey houses
SINGLE_STOREY_TAGS = frozenset({
    "bungalow", "terrace", "cabin", "hut", "shed", "garage", "garages", "carport", "kiosk", "roof",
    "static_caravan", "barn", "farm_auxiliary", "greenhouse", "glasshouse", "pavilion", "toilets", "bunker",
})
#: OSM values of housing blocks: high-rise residential (or single-storey when low)
RESIDENTIAL_TAGS = frozenset({"apartments", "residential", "dormitory", "flats", "farm"})
#: values that say nothing of the use: decided by the other tags and the height
UNKNOWN_TAGS = frozenset({"yes", "block", "building", ""})
#: tags that mark a non-residential use on an untyped building
USE_TAGS = ("amenity", "shop", "office", "tourism")
_FEET_M = 0.3048
_NUMBER = re.compile(r"^\s*([0-9]*[.]?[0-9]+)\s*(m|meters|metres|metre|meter|ft|feet|')?\s*$")
#: footprints smaller than this (m^2) are slivers of the clip, not buildings
MIN_AREA_M2 = 1.0


def parse_metres(value) -> float:
    """A length tag (``12``, ``12.5 m``, ``40 ft``, ``40'``, ``12,5``) in metres; NaN if unreadable."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return math.nan
    m = _NUMBER.match(str(value).strip().lower().replace(",", "."))
    if not m:
        return math.nan
    v = float(m.group(1)) * (_FEET_M if m.group(2) in ("ft", "feet", "'") else 1.0)
    return v if v > 0 else math.nan


def parse_levels(value) -> float:
    """``building:levels`` as a positive number; NaN if unreadable or not positive."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return math.nan
    try:
        v = float(str(value).strip().replace(",", "."))
    except ValueError:
        return math.nan
    return v if math.isfinite(v) and v > 0 else math.nan


def building_height(tags: dict, storey_m: float, default_m: float) -> tuple[float, str]:
    """Height (m) and its source (:data:`HEIGHT_SOURCES`) from a building's tags."""
    h = parse_metres(tags.get("height"))
    if not math.isnan(h):
        return h, "height"
    levels = parse_levels(tags.get("building:levels"))
    if not math.isnan(levels):
        return levels * storey_m, "levels"
    return float(default_m), "default"


def building_type(tags: dict, height_m: float) -> str:
    """The model's building type (:data:`uavfire.city.config.BUILDING_TYPES`) of an OSM building.

    ``building`` values in :data:`VILLA_TAGS` are villas, in :data:`SINGLE_STOREY_TAGS`
    single-storey, in :data:`RESIDENTIAL_TAGS` high-rise residential when at least
    :data:`HIGHRISE_MIN_M` tall (else single-storey). An untyped building
    (:data:`UNKNOWN_TAGS`) is commercial when it carries a use tag (:data:`USE_TAGS`),
    else residential by the same height rule. Every other value (office, retail,
    public, church, school, ...) is commercial.
    """
    v = str(tags.get("building") or "").strip().lower()
    if v in VILLA_TAGS:
        return "villa"
    if v in SINGLE_STOREY_TAGS:
        return "single_storey"
    if v in UNKNOWN_TAGS and any(_present(tags.get(k)) for k in USE_TAGS):
        return "commercial"
    if v in RESIDENTIAL_TAGS or v in UNKNOWN_TAGS:
        return "highrise_residential" if height_m >= HIGHRISE_MIN_M else "single_storey"
    return "commercial"


def _present(v) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v)) and str(v).strip() != ""


def city_label(cfg: OSMCityConfig) -> str:
    """The city's name in results: ``osm-<source stem>`` unless ``city.name`` says otherwise."""
    if cfg.name != "osm":
        return cfg.name
    stem = Path(cfg.source).name.lower()
    for suffix in (".osm.pbf", ".pbf", ".geojson", ".json"):
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    return "osm-" + (re.sub(r"[^a-z0-9_-]+", "-", stem).strip("-") or "city")


# -- reading ---------------------------------------------------------------------
def _source_path(cfg: OSMCityConfig) -> tuple[Path, str]:
    """The file to read and its format (``pbf`` or ``geojson``); raises ConfigError."""
    if cfg.source == HELSINKI:
        _need_pyrosm(cfg)
        return Path(pyrosm.get_data("helsinki_pbf")), "pbf"
    check_source_file(cfg.source)  # again: the file may have changed since the config was built
    fmt = source_format(cfg.source)
    if fmt == "pbf":
        _need_pyrosm(cfg)
    return Path(cfg.source), fmt


def _need_pyrosm(cfg) -> None:
    check(pyrosm is not None, "city.source", cfg.source,
          "reading .osm.pbf needs pyrosm, the osm extra: pip install -e '.[osm]'")


def _read_pbf(path: Path, cfg: OSMCityConfig) -> list[tuple[str, dict, object]]:
    try:
        # a relation that crosses the crop is read whole, then clipped like every footprint
        osm = pyrosm.OSM(str(path), bounding_box=list(cfg.bbox_deg) if cfg.bbox_deg is not None else None,
                         complete_relations=cfg.bbox_deg is not None)
        gdf = osm.get_buildings()
    except Exception as exc:  # pyrosm's errors for a file that is not OSM PBF vary by cause
        raise ConfigError(f"city.source={cfg.source!r} is not allowed; {path} is not a readable OSM PBF "
                          f"extract ({type(exc).__name__}: {exc})") from None
    if gdf is None or len(gdf) == 0:
        return []
    keys = ["building", "height", "building:levels", *USE_TAGS]
    cols = {k: (gdf[k].tolist() if k in gdf.columns else [None] * len(gdf)) for k in keys}
    otype = gdf["osm_type"].tolist() if "osm_type" in gdf.columns else ["way"] * len(gdf)
    ids = gdf["id"].tolist()
    out = []
    for i, geom in enumerate(gdf.geometry.tolist()):
        out.append((f"{otype[i]}/{ids[i]}", {k: cols[k][i] for k in keys}, geom))
    return out


def _read_geojson(path: Path, cfg: OSMCityConfig) -> list[tuple[str, dict, object]]:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"city.source={cfg.source!r} is not allowed; {path} is not GeoJSON ({exc})") from None
    check(isinstance(doc, dict) and doc.get("type") == "FeatureCollection" and isinstance(doc.get("features"), list),
          "city.source", cfg.source, "a GeoJSON source must be a FeatureCollection of building footprints")
    out = []
    for i, f in enumerate(doc["features"]):
        if not isinstance(f, dict) or not isinstance(f.get("geometry"), dict):
            continue
        props = f.get("properties") or {}
        if not _present(props.get("building")) or str(props.get("building")).lower() == "no":
            continue
        try:
            geom = shape(f["geometry"])
        except Exception as exc:  # shapely's errors for a malformed geometry vary
            raise ConfigError(f"city.source={cfg.source!r} is not allowed; feature {i} has a malformed "
                              f"geometry ({exc})") from None
        out.append((str(f.get("id", props.get("@id", props.get("id", i)))), props, geom))
    return out


def _polygons(geoms) -> np.ndarray:
    """Valid (Multi)Polygons of each geometry; None for lines, points and empties."""
    out = np.empty(len(geoms), dtype=object)
    for i, g in enumerate(geoms):
        if g is None or g.is_empty:
            continue
        if not g.is_valid:
            g = shapely.make_valid(g)
        if g.geom_type == "GeometryCollection":
            parts = [p for p in g.geoms if p.geom_type in ("Polygon", "MultiPolygon")]
            g = shapely.union_all(parts) if parts else None
        if g is not None and g.geom_type in ("Polygon", "MultiPolygon") and not g.is_empty:
            out[i] = g
    return out


def read_osm_city(cfg: OSMCityConfig):
    """Read an OSM source into ``(buildings, derived_cfg, top_z)``.

    Returns
    -------
    buildings : DataFrame
        The buildings table (:data:`uavfire.city.table.COLUMNS`, the rectangle
        being each footprint's bounding box) plus :data:`EXTRA_COLUMNS`.
    derived_cfg : OSMCityConfig
        ``cfg`` with ``name`` (:func:`city_label`), ``width_m``, ``depth_m`` and the
        origin derived from the source.
    top_z : ndarray of int64, (ny, nx)
        Building voxels per ground column, from the polygons.

    Raises
    ------
    ConfigError
        A source that is missing, not OSM or GeoJSON, or holds no buildings; a
        building taller than ``city.height_m``; a grid over the voxel cap.
    """
    path, fmt = _source_path(cfg)
    feats = _read_pbf(path, cfg) if fmt == "pbf" else _read_geojson(path, cfg)
    polys_ll = _polygons([g for _, _, g in feats])
    if cfg.bbox_deg is not None:
        w, s, e, n = cfg.bbox_deg
        clip = shapely.box(w, s, e, n)
        polys_ll = _polygons(list(shapely.intersection(polys_ll, clip)))  # None stays None
    keep = np.flatnonzero([p is not None for p in polys_ll])
    check(keep.size > 0, "city.source", cfg.source, "holds no building footprints" +
          (f" inside city.bbox_deg={list(cfg.bbox_deg)}" if cfg.bbox_deg is not None else ""))
    feats = [feats[i] for i in keep]
    polys_ll = polys_ll[keep]

    # the origin: the south-west corner of the extent, found in a frame at the centre
    if cfg.bbox_deg is not None:
        w, s, e, n = cfg.bbox_deg
        origin = GeoFrame(s, w, cfg.origin_alt_m)
        margin = 0.0
    else:
        lon0, lat0, lon1, lat1 = shapely.total_bounds(polys_ll)
        centre = GeoFrame(0.5 * (lat0 + lat1), 0.5 * (lon0 + lon1), cfg.origin_alt_m)
        x0, y0, _, _ = shapely.total_bounds(_project(polys_ll, centre))
        lat, lon, _ = centre.to_wgs84(x0 - cfg.margin_m, y0 - cfg.margin_m)
        origin = GeoFrame(float(lat), float(lon), cfg.origin_alt_m)
        margin = cfg.margin_m
    polys = _project(polys_ll, origin)
    if cfg.bbox_deg is not None:
        ex, ny_, _ = origin.from_wgs84([s, n], [e, w])
        # to the centimetre: the corners' projection noise must not add a cell
        width_m, depth_m = round(float(ex[0]), 2), round(float(ny_[1]), 2)
        polys = shapely.intersection(polys, shapely.box(0.0, 0.0, width_m, depth_m))
    else:
        _, _, x1, y1 = shapely.total_bounds(polys)
        width_m, depth_m = float(x1 + margin), float(y1 + margin)
        # the aeqd frame moved from the centre to the corner: footprints can shift by
        # millimetres, never out of the grid
        polys = shapely.intersection(polys, shapely.box(0.0, 0.0, width_m, depth_m))
    area = shapely.area(polys)
    ok = area >= MIN_AREA_M2
    check(ok.any(), "city.source", cfg.source, "holds no building footprints of at least 1 m^2")
    feats = [f for f, k in zip(feats, ok) if k]
    polys = polys[ok]
    derived = dataclasses.replace(cfg, name=city_label(cfg), width_m=width_m, depth_m=depth_m,
                                  origin_lat_deg=origin.lat_deg, origin_lon_deg=origin.lon_deg)

    heights, sources, types = [], [], []
    for _, tags, _ in feats:
        h, src = building_height(tags, cfg.storey_m, cfg.default_height_m)
        heights.append(h)
        sources.append(src)
        types.append(building_type(tags, h))
    heights = np.asarray(heights, dtype=np.float64)
    tallest = int(np.argmax(heights))
    check(heights[tallest] <= derived.height_m, "city.height_m", derived.height_m,
          f"building {feats[tallest][0]} is {heights[tallest]:.1f} m tall; the grid top must be above every "
          "building (raise city.height_m and city.band_max_m)")
    bounds = shapely.bounds(polys)
    buildings = pd.DataFrame({
        "id": np.arange(len(polys), dtype=np.int64),
        "x_m": 0.5 * (bounds[:, 0] + bounds[:, 2]),
        "y_m": 0.5 * (bounds[:, 1] + bounds[:, 3]),
        "width_m": bounds[:, 2] - bounds[:, 0],
        "depth_m": bounds[:, 3] - bounds[:, 1],
        "height_m": heights,
        "type": types,
        "cluster": np.array([BUILDING_TYPES.index(t) for t in types], dtype=np.int64),
    })
    buildings = validate_buildings(buildings, source=f"city.source={cfg.source}")
    buildings["osm_id"] = [f[0] for f in feats]
    buildings["height_source"] = sources
    buildings["footprint_wkt"] = shapely.to_wkt(polys, rounding_precision=3)
    top = polygon_tops(polys, heights, derived)
    return buildings[COLUMNS + EXTRA_COLUMNS], derived, top


def _project(polys_ll: np.ndarray, frame: GeoFrame) -> np.ndarray:
    """Lon/lat polygons into a frame's world metres."""

    def fwd(coords):
        x, y, _ = frame.from_wgs84(coords[:, 1], coords[:, 0])
        return np.column_stack([x, y])

    return shapely.transform(polys_ll, fwd)


def height_guesses(buildings: pd.DataFrame) -> dict[str, int]:
    """Buildings per height source (:data:`HEIGHT_SOURCES`); ``default`` counts the guesses."""
    counts = buildings["height_source"].value_counts()
    return {s: int(counts.get(s, 0)) for s in HEIGHT_SOURCES}
