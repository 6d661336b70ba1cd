"""Real cities from OpenStreetMap (uavfire.city.osm): footprints, heights, types, grid, bad input.

Two sources: a GeoJSON drawn here by hand, whose touched cells are counted on paper,
and the Helsinki extract that pyrosm ships, checked against counts read straight from
the extract with pyrosm and pandas.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pyrosm
import pytest
import shapely

from uavfire.city import build_city
from uavfire.city.config import OSMCityConfig
from uavfire.city.osm import building_height, building_type, parse_levels, parse_metres, read_osm_city
from uavfire.config import ConfigError, compose, resolve
from uavfire.fire import sample_fires
from uavfire.geo import GeoFrame
from uavfire.grid import BUILDING, FREE

REPO = Path(__file__).resolve().parent.parent
ORIGIN = (60.0, 25.0)
EXTENT_M = (100.0, 80.0)
FRAME = GeoFrame(*ORIGIN)


def _ring_ll(xy):
    lat, lon, _ = FRAME.to_wgs84([p[0] for p in xy], [p[1] for p in xy])
    ring = [[float(a), float(b)] for a, b in zip(lon, lat)]
    return ring + [ring[0]]


def _feature(xy, **props):
    return {"type": "Feature", "properties": props, "geometry": {"type": "Polygon", "coordinates": [_ring_ll(xy)]}}


#: an L-shaped office (20 m tag), a triangle of apartments (4 levels), a house (no height)
L_SHAPE = [(11, 11), (29, 11), (29, 19), (19, 19), (19, 29), (11, 29)]
TRIANGLE = [(52, 12), (67, 12), (52, 27)]  # hypotenuse x + y = 79: no cell corner on it
HOUSE = [(81, 51), (89, 51), (89, 59), (81, 59)]
#: cells (ix, iy) each touches, counted on paper at 5 m
L_CELLS = {(x, y) for y in (2, 3) for x in (2, 3, 4, 5)} | {(x, y) for y in (4, 5) for x in (2, 3)}
TRI_CELLS = {(x, y) for y in range(2, 6) for x in range(10, 14) if x + y < 16}
HOUSE_CELLS = {(16, 10), (17, 10), (16, 11), (17, 11)}


def bbox_deg():
    lat, lon, _ = FRAME.to_wgs84([0.0, EXTENT_M[0]], [0.0, EXTENT_M[1]])
    return [ORIGIN[1], ORIGIN[0], float(lon[1]), float(lat[1])]


@pytest.fixture(scope="module")
def geojson(tmp_path_factory) -> Path:
    feats = [
        _feature(L_SHAPE, building="office", height="20 m", **{"@id": "way/1"}),
        _feature(TRIANGLE, building="apartments", **{"building:levels": "4"}),
        _feature(HOUSE, building="house"),
        _feature([(40, 60), (45, 60), (45, 65)], building="no"),  # not a building
        {"type": "Feature", "properties": {"building": "yes"},
         "geometry": {"type": "LineString", "coordinates": _ring_ll([(30, 40), (35, 45)])}},  # not a footprint
    ]
    path = tmp_path_factory.mktemp("osm") / "tiny.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


@pytest.fixture(scope="module")
def tiny(geojson):
    return build_city(OSMCityConfig(source=str(geojson), bbox_deg=bbox_deg(), height_m=40.0, band_max_m=35.0), 0)


def _cells(top, h_vox):
    ys, xs = np.nonzero(top == h_vox)
    return set(zip(xs.tolist(), ys.tolist()))


def test_polygons_block_every_cell_they_touch_and_no_other(tiny):
    assert tiny.city_type == "osm-tiny"
    assert tiny.grid.shape[1:] == (16, 20)  # 80 m x 100 m at 5 m
    top = tiny.top_z
    assert _cells(top, 4) == L_CELLS  # 20 m
    assert _cells(top, 3) == TRI_CELLS  # 4 levels x 3 m = 12 m
    assert _cells(top, 2) == HOUSE_CELLS  # the 9 m default
    assert int((top > 0).sum()) == len(L_CELLS) + len(TRI_CELLS) + len(HOUSE_CELLS)
    # the grid: building voxels exactly the columns, below their tops
    occ = tiny.grid.occ
    assert int((occ == BUILDING).sum()) == int(top.sum())
    for x, y in L_CELLS:
        assert (occ[:4, y, x] == BUILDING).all() and occ[4, y, x] != BUILDING
    bx, by, bz = tiny.base_voxel
    assert top[by, bx] == 0 and occ[bz, by, bx] == FREE


def test_heights_types_and_extra_columns(tiny):
    b = tiny.buildings.set_index("osm_id")
    assert len(b) == 3
    assert b.loc["way/1", "height_m"] == 20.0 and b.loc["way/1", "height_source"] == "height"
    assert b.loc["way/1", "type"] == "commercial"
    tri, house = b[b.type == "highrise_residential"].iloc[0], b[b.type == "villa"].iloc[0]
    assert (tri.height_m, tri.height_source) == (12.0, "levels")
    assert (house.height_m, house.height_source) == (9.0, "default")
    # the rectangle columns are the bounding box of the polygon, in the city's metres
    assert b.loc["way/1", "x_m"] == pytest.approx(20.0, abs=0.01)
    assert b.loc["way/1", "width_m"] == pytest.approx(18.0, abs=0.01)
    poly = shapely.from_wkt(b.loc["way/1", "footprint_wkt"])
    assert poly.area == pytest.approx(18 * 8 + 8 * 10, rel=1e-4)
    cfg = tiny.cfg
    assert (cfg.origin_lat_deg, cfg.origin_lon_deg) == ORIGIN
    assert cfg.width_m == pytest.approx(EXTENT_M[0], abs=0.05) and cfg.depth_m == pytest.approx(EXTENT_M[1], abs=0.05)


def test_a_box_footprint_matches_the_box_voxeliser(tiny):
    from uavfire.city.voxel import column_tops, footprint_voxels, polygon_tops

    boxes = pd.DataFrame({"id": [0, 1], "x_m": [22.5, 61.0], "y_m": [30.0, 41.3], "width_m": [15.0, 7.1],
                          "depth_m": [10.0, 12.9], "height_m": [12.0, 31.0], "type": "commercial", "cluster": 0})
    polys = [shapely.box(x - w / 2, y - d / 2, x + w / 2, y + d / 2)
             for x, y, w, d in zip(boxes.x_m, boxes.y_m, boxes.width_m, boxes.depth_m)]
    np.testing.assert_array_equal(polygon_tops(polys, boxes.height_m.to_numpy(), tiny.cfg),
                                  column_tops(boxes, tiny.cfg, footprint_voxels(boxes, tiny.cfg)))


@pytest.mark.parametrize("tags,height,source", [
    ({"height": "14.5"}, 14.5, "height"), ({"height": "40 ft"}, 40 * 0.3048, "height"),
    ({"height": "12,5 m", "building:levels": "9"}, 12.5, "height"), ({"height": "tall", "building:levels": "3.5"}, 10.5, "levels"),
    ({"building:levels": "0"}, 9.0, "default"), ({}, 9.0, "default"),
])
def test_height_rule(tags, height, source):
    h, src = building_height(tags, storey_m=3.0, default_m=9.0)
    assert (src, h) == (source, pytest.approx(height))


def test_type_rule():
    assert building_type({"building": "detached"}, 8) == "villa"
    assert building_type({"building": "shed"}, 3) == "single_storey"
    assert building_type({"building": "apartments"}, 30) == "highrise_residential"
    assert building_type({"building": "apartments"}, 6) == "single_storey"
    assert building_type({"building": "yes", "shop": "bakery"}, 6) == "commercial"
    assert building_type({"building": "yes"}, 21) == "highrise_residential"
    assert building_type({"building": "cathedral"}, 40) == "commercial"
    assert math.isnan(parse_metres("-3")) and math.isnan(parse_levels("many"))


# -- the Helsinki extract -----------------------------------------------------------


@pytest.fixture(scope="module")
def helsinki():
    return build_city(resolve(compose(["city=osm", "city.source=helsinki"])).city, 0)


@pytest.fixture(scope="module")
def extract():
    """The extract's buildings as pyrosm reads them, with areas in the Finnish grid (EPSG:3067)."""
    gdf = pyrosm.OSM(pyrosm.get_data("helsinki_pbf")).get_buildings()
    gdf["area_m2"] = shapely.area(shapely.make_valid(gdf.to_crs(3067).geometry.to_numpy()))
    return gdf


def test_helsinki_buildings_and_height_guesses_match_the_extract(helsinki, extract):
    b = helsinki.buildings
    kept = extract[extract.area_m2 >= 1.0]  # zero-area ways and slivers are no footprints
    assert len(extract) == 486 and len(b) == len(kept) == 480
    assert set(b.osm_id) == {f"{t}/{i}" for t, i in zip(kept.osm_type, kept.id)}
    h = pd.to_numeric(kept["height"].str.removesuffix(" m"), errors="coerce")  # one is tagged "12.13 m"
    lv = pd.to_numeric(kept["building:levels"], errors="coerce")
    n_height = int((h > 0).sum())
    n_levels = int(((lv > 0) & ~(h > 0)).sum())
    counts = b.height_source.value_counts()
    assert (counts["height"], counts["levels"], counts["default"]) == (n_height, n_levels, len(kept) - n_height - n_levels)
    assert (counts["height"], counts["levels"], counts["default"]) == (17, 148, 315)
    # the footprints keep their area (the local frame against Finland's own grid)
    ours = shapely.area(shapely.from_wkt(b.footprint_wkt.to_numpy()))
    theirs = kept.set_index(kept.osm_type + "/" + kept.id.astype(str)).loc[b.osm_id, "area_m2"].to_numpy()
    assert ours.sum() == pytest.approx(theirs.sum(), rel=2e-3)


def test_helsinki_voxels_match_a_brute_force_raster(helsinki):
    """Every ground cell whose square overlaps a footprint with positive area is blocked, and no other."""
    c = helsinki.cfg.cell_m
    polys = shapely.from_wkt(helsinki.buildings.footprint_wkt.to_numpy())
    ny, nx = helsinki.top_z.shape
    iy, ix = np.mgrid[0:ny, 0:nx]
    cells = shapely.box(ix.ravel() * c, iy.ravel() * c, (ix.ravel() + 1) * c, (iy.ravel() + 1) * c)
    # every (cell, footprint) pair that touches at all, then the area of each overlap
    # (intersecting each cell with the union of all footprints took 25 s)
    ci, pj = shapely.STRtree(polys).query(cells, predicate="intersects")
    pos = shapely.area(shapely.intersection(cells[ci], polys[pj])) > 1e-9
    want = np.zeros(ny * nx, bool)
    want[ci[pos]] = True
    want = want.reshape(ny, nx)
    np.testing.assert_array_equal(helsinki.top_z > 0, want)
    assert int((helsinki.grid.occ == BUILDING).sum()) == int(helsinki.top_z.sum())
    # per column, the tallest footprint over it sets the top
    assert int(helsinki.top_z.max()) == math.ceil(helsinki.buildings.height_m.max() / c - 1e-9)


def test_a_bbox_crops_the_extract_and_sets_the_origin():
    bbox = [24.94, 60.165, 24.95, 60.172]
    b, cfg, top = read_osm_city(OSMCityConfig(bbox_deg=bbox))
    assert (cfg.origin_lat_deg, cfg.origin_lon_deg) == (60.165, 24.94)
    assert cfg.width_m == pytest.approx(555.2, abs=0.5) and cfg.depth_m == pytest.approx(779.9, abs=0.5)  # 0.01 deg
    assert 0 < len(b) < 480 and top.shape == cfg.shape[1:]
    polys = shapely.from_wkt(b.footprint_wkt.to_numpy())
    x0, y0, x1, y1 = shapely.total_bounds(polys)
    assert x0 >= 0 and y0 >= 0 and x1 <= cfg.width_m and y1 <= cfg.depth_m


def test_helsinki_fires_and_planning_run_unchanged(helsinki):
    cfg = resolve(compose(["city=osm"]))
    fires = sample_fires(helsinki, cfg.fire, 0, 2.0)
    assert len(fires) > 0
    occ = helsinki.grid.occ
    for f in fires.itertuples():
        assert occ[f.goal_z, f.goal_y, f.goal_x] == FREE
    again = sample_fires(build_city(cfg.city, 0), cfg.fire, 0, 2.0)
    pd.testing.assert_frame_equal(fires, again)  # (city type, seed) decide the fires


@pytest.mark.slow
def test_bench_runs_on_helsinki_and_the_report_draws_it(tmp_path):
    out = tmp_path / "res"
    r = subprocess.run([sys.executable, "-m", "uavfire.bench", "city=osm", "city.source=helsinki",
                        "planner=improved_astar", "reps=2", "days=1", f"out={out}"],
                       capture_output=True, text=True, cwd=REPO, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    m = pd.read_parquet(out / "missions")
    assert set(m.city.astype(str)) == {"osm-helsinki"} and len(m) > 0 and (m.status == "ok").any()
    r = subprocess.run([sys.executable, "-m", "uavfire.report", str(out)], capture_output=True, text=True, cwd=REPO,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (out / "report" / "city_osm-helsinki_top.png").stat().st_size > 10_000
    assert (out / "report" / "city_osm-helsinki_3d.png").stat().st_size > 10_000
    # and its missions export, geo-referenced in Helsinki
    from uavfire.export.__main__ import main as export_main

    ok = m[m.status == "ok"].iloc[0]
    assert export_main([str(out), "--city", "osm-helsinki", "--planner", "improved_astar", "--seed", str(ok.seed),
                        "--fire", str(ok.fire_id), "--format", "plan", "--out", str(tmp_path / "plans")]) == 0
    for f in (tmp_path / "plans").glob("*.plan"):
        lat, lon, _ = json.loads(f.read_text())["mission"]["plannedHomePosition"]
        assert 60.16 < lat < 60.18 and 24.93 < lon < 24.96


# -- bad input ----------------------------------------------------------------------


def _bench(tmp_path, *overrides):
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "uavfire.bench", "city=osm", "reps=1", "days=1", f"out={out}", *overrides],
                       capture_output=True, text=True, cwd=REPO, timeout=300)
    written = [p for p in out.rglob("*") if p.is_file()] if out.exists() else []
    return r, written


def test_missing_file_is_refused_before_any_work(tmp_path):
    with pytest.raises(ConfigError, match="city.source.*no such file"):
        resolve(compose(["city=osm", f"city.source={tmp_path / 'nowhere.osm.pbf'}"]))
    with pytest.raises(ConfigError, match="city.source.*osm.pbf"):
        resolve(compose(["city=osm", f"city.source={tmp_path / 'city.shp'}"]))


@pytest.mark.parametrize("name,content,match", [
    ("junk.osm.pbf", b"this is not a protobuf", "not an OSM PBF"),
    ("junk.geojson", b"PK\x03\x04zipped", "not GeoJSON"),
    ("list.geojson", b"[1, 2]", "not GeoJSON"),
])
def test_a_file_that_is_not_osm_is_refused(tmp_path, name, content, match):
    p = tmp_path / name
    p.write_bytes(content)
    with pytest.raises(ConfigError, match=match):
        resolve(compose(["city=osm", f"city.source={p}"]))


def test_no_buildings_and_a_grid_over_the_cap_exit_2_and_write_nothing(tmp_path, geojson):
    empty = tmp_path / "empty.geojson"
    empty.write_text(json.dumps({"type": "FeatureCollection", "features": [
        _feature(HOUSE, building="no"), {"type": "Feature", "properties": {"name": "a park"}, "geometry": None}]}))
    r, written = _bench(tmp_path, f"city.source={empty}")
    assert r.returncode == 2 and "holds no building footprints" in r.stderr and written == []
    w, s, _, _ = bbox_deg()
    r, written = _bench(tmp_path, f"city.source={geojson}", f"city.bbox_deg=[{w},{s},{w + 0.5},{s + 0.5}]")
    assert r.returncode == 2 and "city.cell_m" in r.stderr and "the cap is" in r.stderr and written == []
    # a grid top below the tallest building
    with pytest.raises(ConfigError, match="city.height_m"):
        read_osm_city(OSMCityConfig(source=str(geojson), height_m=15.0, band_max_m=14.0))


@pytest.mark.parametrize("override,key", [
    ("city.width_m=500", "city.width_m"), ("city.origin_lat_deg=60", "city.origin_lat_deg"),
    ("city.storey_m=0", "city.storey_m"), ("city.bbox_deg=[25,60,24,61]", "city.bbox_deg"),
    ("city.origin_alt_m=1e5", "city.origin_alt_m"),
])
def test_osm_config_checks_name_the_key(override, key):
    with pytest.raises(ConfigError, match=key):
        resolve(compose(["city=osm", override]))


def test_a_stored_config_rebuilds_its_city_for_check_and_export(helsinki):
    from omegaconf import OmegaConf

    from uavfire.check import _grid_for
    from uavfire.city.config import CityConfig, city_config

    stored = OmegaConf.to_container(compose(["city=osm"]), resolve=True)
    cfg = city_config(stored["city"])
    assert isinstance(cfg, OSMCityConfig) and cfg.source == "helsinki"
    grid, why = _grid_for(stored, 0)
    assert why is None and grid.shape == helsinki.grid.shape
    small = city_config({**OmegaConf.to_container(compose(["city=small"]), resolve=True)["city"], "retired_key": 1})
    assert type(small) is CityConfig and small.name == "small"
