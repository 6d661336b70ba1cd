"""City model: layout, heights (eq. 1-2), table I/O, voxelisation, base, determinism, bad input."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from uavfire.city import (
    COLUMNS,
    CityConfig,
    TableError,
    build_city,
    read_buildings,
    validate_buildings,
    voxelise,
    write_buildings,
)
from uavfire.city.__main__ import main as city_main
from uavfire.city.layout import lognormal_truncated_ppf, weibull_shifted_ppf
from uavfire.city.model import city_code, scenario_rng
from uavfire.config import compose, resolve
from uavfire.errors import ConfigError
from uavfire.grid import BUILDING, FREE, NO_FLY

REPO = Path(__file__).resolve().parent.parent


# -- fixtures -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def presets():
    """The three presets as resolved CityConfig objects (composed through Hydra)."""
    return {n: resolve(compose([f"city={n}"])).city for n in ("small", "dual", "large")}


@pytest.fixture(scope="module")
def small(presets):
    return build_city(presets["small"], 0)


def tiny_cfg(**kw) -> CityConfig:
    """One 100 m block between two 20 m streets: 140 m x 140 m x 40 m at 5 m."""
    base = dict(
        name="tiny", width_m=140.0, depth_m=140.0, height_m=40.0, cell_m=5.0, h_max_m=35.0,
        band_min_m=10.0, band_max_m=25.0,
        clusters=[{"type": "commercial", "x_m": 70.0, "y_m": 70.0, "radius_m": 50.0, "lots": 1}],
    )  # fmt: skip
    base.update(kw)
    return CityConfig(**base)


def one_building(**kw) -> pd.DataFrame:
    row = dict(id=0, x_m=32.5, y_m=40.0, width_m=15.0, depth_m=10.0, height_m=12.0, type="commercial", cluster=0)
    row.update(kw)
    return pd.DataFrame([row])


# -- presets --------------------------------------------------------------------------


def test_presets_compose_and_large_has_50m_voxels(presets):
    assert presets["small"].name == "small" and presets["dual"].name == "dual"
    nz, ny, nx = presets["large"].shape
    assert nz * ny * nx >= 50_000_000
    assert presets["large"].cell_m == 5.0
    assert sum(c.type == "commercial" for c in presets["dual"].clusters) == 2
    assert sum(c.type == "commercial" for c in presets["small"].clusters) == 1
    large = presets["large"]
    assert sum(c.type == "commercial" for c in large.clusters) == 1
    assert sum(c.type != "commercial" for c in large.clusters) >= 3


def test_city_object(small, presets):
    b = small.buildings
    assert list(b.columns) == COLUMNS
    assert set(b["type"]) <= {"commercial", "highrise_residential", "single_storey", "villa"}
    assert b["id"].is_unique and len(b) > 500
    assert small.grid.shape == presets["small"].shape
    assert small.city_type == "small" and small.seed == 0
    assert np.allclose(small.base_m, small.grid.voxel_to_world(small.base_voxel))


# -- heights ----------------------------------------------------------------------------


def _trunc_lognorm_cdf(h, mu=4.5, sigma=0.6, h_max=200.0):
    d = stats.lognorm(s=sigma, scale=math.exp(mu))
    return d.cdf(h) / d.cdf(h_max)


def test_lognormal_sampler_ks():
    u = np.random.default_rng(1).random(4000)
    h = lognormal_truncated_ppf(u, 4.5, 0.6, 200.0)
    assert h.max() < 200.0 and h.min() > 0
    assert stats.kstest(h, _trunc_lognorm_cdf).pvalue > 1e-3
    # the parameters as printed in the paper (sigma = 4.5, mu = 0.6) are rejected
    assert stats.kstest(h, lambda x: _trunc_lognorm_cdf(x, mu=0.6, sigma=4.5)).pvalue < 1e-6


def test_lognormal_sampler_matches_scipy_quantile():
    """The stdlib quantile the sampler uses agrees with scipy's ndtr/ndtri form of eq. 1."""
    from scipy import special

    u = np.concatenate([[0.0, 1e-300, 0.5, 1.0 - 2.0**-53], np.random.default_rng(2).random(20000)])
    for mu, sigma, h_max in ((4.5, 0.6, 200.0), (4.5, 0.6, 400.0), (3.0, 1.2, 60.0)):
        f_max = special.ndtr((math.log(h_max) - mu) / sigma)
        ref = np.exp(mu + sigma * special.ndtri(u * f_max))
        h = lognormal_truncated_ppf(u, mu, sigma, h_max)
        assert h[0] == 0.0 and np.all(h[1:] > 0) and np.all(h < h_max)
        np.testing.assert_allclose(h, ref, rtol=1e-13, atol=0)
    odd = np.array([np.nan, -0.5, 1.5])  # never drawn, but NaN where ndtri gives NaN, never a height
    assert np.isnan(lognormal_truncated_ppf(odd, 4.5, 0.6, 200.0)).all()


def test_commercial_heights_in_city_ks():
    cfg = CityConfig(
        name="ks_comm", width_m=3000.0, depth_m=3000.0, height_m=200.0, h_max_m=200.0, band_max_m=190.0,
        clusters=[{"type": "commercial", "x_m": 1500.0, "y_m": 1500.0, "radius_m": 2000.0, "lots": 2000}],
    )  # fmt: skip
    city = build_city(cfg, 4)
    h = city.buildings["height_m"].to_numpy()
    assert len(h) == 2000 and not city.overlap.any()
    assert h.max() <= 200.0
    assert stats.kstest(h, _trunc_lognorm_cdf).pvalue > 1e-3
    # untruncated median e^4.5 = 90 m; truncation at 200 m lowers it to F^-1(F(200) / 2)
    median = lognormal_truncated_ppf(0.5, 4.5, 0.6, 200.0)
    assert 80.0 < median < 90.0 and abs(np.median(h) - median) < 4.0


def test_weibull_sampler_ks():
    u = np.random.default_rng(2).random(4000)
    h = weibull_shifted_ppf(u, 25.0, 1.7, 10.0, 1e4)
    ref = stats.weibull_min(c=1.7, loc=10.0, scale=25.0)
    assert h.min() >= 10.0
    assert stats.kstest(h, ref.cdf).pvalue > 1e-3
    assert stats.kstest(h, stats.weibull_min(c=1.7, loc=10.0, scale=35.0).cdf).pvalue < 1e-6


def test_residential_heights_in_city_ks():
    """Three residential clusters; each building follows its cluster's drawn (lam, k), eq. 2."""
    cfg = CityConfig(
        name="ks_res", width_m=3600.0, depth_m=3600.0, height_m=250.0, h_max_m=240.0, band_max_m=240.0,
        clusters=[
            {"type": "highrise_residential", "x_m": 1100.0, "y_m": 1100.0, "radius_m": 450.0, "lots": 1000},
            {"type": "single_storey", "x_m": 2700.0, "y_m": 900.0, "radius_m": 350.0, "lots": 450},
            {"type": "villa", "x_m": 1800.0, "y_m": 2700.0, "radius_m": 350.0, "lots": 450},
        ],
    )  # fmt: skip
    city = build_city(cfg, 5)
    b = city.buildings
    for row in city.clusters.itertuples():
        h = b.loc[b["cluster"] == row.cluster, "height_m"].to_numpy()
        assert len(h) >= 550
        assert (b.loc[b["cluster"] == row.cluster, "type"] == row.type).all()
        t1 = cfg.residential[row.type]
        assert abs(row.lam_m - t1.lam_m) <= t1.lam_pm_m and abs(row.k - t1.k) <= t1.k_pm
        assert h.min() >= t1.h_min_m
        d = stats.weibull_min(c=row.k, loc=row.h_min_m, scale=row.lam_m)
        assert stats.kstest(h, lambda x: d.cdf(x) / d.cdf(cfg.h_max_m)).pvalue > 1e-3, row.type


def test_cluster_parameters_vary_within_table1_ranges(presets):
    cfg = presets["small"]
    lams = []
    for seed in range(5):
        cl = build_city(cfg, seed).clusters
        res = cl[cl["type"] != "commercial"]
        for row in res.itertuples():
            t1 = cfg.residential[row.type]
            assert t1.lam_m - t1.lam_pm_m <= row.lam_m <= t1.lam_m + t1.lam_pm_m
            assert t1.k - t1.k_pm <= row.k <= t1.k + t1.k_pm
        lams.append(res["lam_m"].to_numpy())
    assert np.ptp(np.array(lams), axis=0).min() > 0  # drawn, not fixed


@pytest.mark.parametrize("name", ["small", "dual", "large"])
def test_heights_respect_bounds(presets, name):
    cfg = presets[name]
    from uavfire.city.layout import generate_buildings  # no voxelisation needed

    cols, _, _ = generate_buildings(cfg, scenario_rng(name, 0, 0))
    b = pd.DataFrame(cols)
    for t, r in cfg.residential.items():
        assert (b.loc[b["type"] == t, "height_m"] >= r.h_min_m).all(), t
    assert (b["height_m"] <= cfg.h_max_m).all()
    assert (b["height_m"] > 0).all()


def test_overlap_makes_buildings_taller():
    """Coincident commercial and high-rise clusters: overlap plots get the taller of two draws."""
    cfg = CityConfig(
        name="ovl", width_m=2400.0, depth_m=2400.0,
        clusters=[
            {"type": "commercial", "x_m": 1200.0, "y_m": 1200.0, "radius_m": 250.0, "lots": 200},
            {"type": "highrise_residential", "x_m": 1200.0, "y_m": 1200.0, "radius_m": 250.0, "lots": 200},
        ],
    )  # fmt: skip
    city = build_city(cfg, 0)
    h = city.buildings["height_m"].to_numpy()
    t = city.buildings["type"].to_numpy()
    ovl = city.overlap
    assert ovl.sum() > 50 and (~ovl & (t == "commercial")).sum() > 20 and (~ovl & (t != "commercial")).sum() > 20
    # max of a lognormal(4.5, 0.6) and a Weibull(50, 2.3, 30) draw: taller than either alone
    assert np.median(h[ovl]) > np.median(h[~ovl & (t == "commercial")]) + 5
    assert np.median(h[ovl]) > np.median(h[~ovl & (t != "commercial")]) + 5
    assert (t[ovl] == "commercial").any() and (t[ovl] != "commercial").any()  # the taller draw keeps its type


# -- layout -------------------------------------------------------------------------------


def _street_centres_m(extent_m, block_m, street_m):
    """Street centre lines along one axis of the lattice street, block, street, ..., street,
    centred in the extent (the layout of docs/model.md, written out here independently)."""
    centres = []
    n_blocks = 0
    while (n_blocks + 1) * (block_m + street_m) + street_m <= extent_m + 1e-9:
        n_blocks += 1
    used = n_blocks * (block_m + street_m) + street_m
    margin = (extent_m - used) / 2
    for k in range(n_blocks + 1):
        centres.append(margin + street_m / 2 + k * (block_m + street_m))
    return np.array(centres)


def test_streets_are_free_corridors(small):
    cfg = small.cfg
    sx = _street_centres_m(cfg.width_m, cfg.block_m, cfg.street_m)
    sy = _street_centres_m(cfg.depth_m, cfg.block_m, cfg.street_m)
    c = cfg.cell_m
    half = 0.5 * cfg.street_m
    xs = (np.arange(small.grid.nx) + 0.5) * c
    ys = (np.arange(small.grid.ny) + 0.5) * c
    in_x = (np.abs(xs[:, None] - sx[None, :]) < half - c / 2).any(axis=1)
    in_y = (np.abs(ys[:, None] - sy[None, :]) < half - c / 2).any(axis=1)
    assert in_x.sum() > 0 and in_y.sum() > 0
    assert (small.top_z[:, in_x] == 0).all()
    assert (small.top_z[in_y, :] == 0).all()


def test_density_falls_off_from_centre(small):
    cl = small.clusters.iloc[0]
    b = small.buildings
    r = np.hypot(b["x_m"] - cl.x_m, b["y_m"] - cl.y_m)
    own = b["cluster"] == 0
    near = (own & (r < cl.radius_m)).sum() / (math.pi * cl.radius_m**2)
    far = (own & (r > 2 * cl.radius_m) & (r < 3 * cl.radius_m)).sum() / (math.pi * 5 * cl.radius_m**2)
    assert near > 3 * far


# -- voxelisation, band and base ---------------------------------------------------------------


def test_voxelise_hand_drawn_building():
    cfg = tiny_cfg(band_min_m=0.0, band_max_m=40.0)
    grid = voxelise(one_building(), cfg)  # x 25..40, y 35..45, h 12
    occ = grid.occ
    assert occ.shape == (8, 28, 28)
    expect = np.zeros_like(occ)
    expect[0:3, 7:9, 5:8] = BUILDING  # y 35..45 touches cells 7 and 8; z 0..15 (conservative)
    assert np.array_equal(occ, expect)
    assert grid.cell_m == 5.0 and grid.origin_m == (0.0, 0.0, 0.0)


def test_band_marked_and_takeoff_shaft_free(small):
    occ = small.grid.occ
    z_lo, z_hi = small.band_z
    assert z_lo == 2 and small.band_m == (10.0, 240.0)
    bx, by, bz = small.base_voxel
    assert bz == 0 and small.grid.is_free(small.base_voxel)
    assert (occ[:z_lo, by, bx] == FREE).all() and occ[z_lo, by, bx] == FREE
    below = occ[:z_lo]
    assert np.count_nonzero(below == FREE) == z_lo  # only the shaft is free below the band
    assert not (occ[z_hi + 1 :] == FREE).any()
    assert (occ[z_lo : z_hi + 1] != NO_FLY).all()  # no no-fly zones in the preset
    # the obstacle grid has no band
    free_ground = small.obstacle_grid().occ[0]
    assert np.array_equal(free_ground == BUILDING, small.top_z > 0)
    assert (free_ground[small.top_z == 0] == FREE).all()


def test_no_fly_box_and_base_avoids_it():
    box = {"x0_m": 50.0, "x1_m": 90.0, "y0_m": 50.0, "y1_m": 90.0, "z0_m": 0.0, "z1_m": 40.0}
    cfg = tiny_cfg(clusters=[{"type": "villa", "x_m": 30.0, "y_m": 30.0, "radius_m": 10.0, "lots": 1}], no_fly=[box])
    b = one_building(x_m=40.0, y_m=40.0, width_m=10.0, depth_m=10.0, height_m=20.0)
    grid = voxelise(b, cfg)
    occ = grid.occ
    # centres 52.5..87.5 are inside the box; building voxels stay 1
    assert (occ[2:5, 10:18, 10:18] == NO_FLY).all()
    assert occ[2, 9, 9] == FREE and occ[2, 18, 18] == FREE
    assert (occ[0:4, 7:9, 7:9] == BUILDING).all()
    # the requested base (city centre) is inside the box: the nearest open column is used
    from uavfire.city.voxel import voxelise_full

    _, base, _, _ = voxelise_full(b, cfg)
    bx, by, _ = base
    assert not (10 <= bx < 18 and 10 <= by < 18)
    assert (occ[:3, by, bx] == FREE).all()


@pytest.mark.parametrize("seed", range(4))
def test_near_buildings_is_the_distance_transform_rule(seed):
    """The clearance window ORed in marks the columns scipy's distance transform marks, on
    random maps and clearances (the large ones take the transform's own path)."""
    from scipy import ndimage

    from uavfire.city.voxel import near_buildings

    rng = np.random.default_rng(seed)
    for _ in range(60):
        ny, nx = (int(v) for v in rng.integers(1, 50, 2))
        built = rng.random((ny, nx)) < rng.choice([0.002, 0.02, 0.2, 0.6])
        built[rng.integers(ny), rng.integers(nx)] = True
        cell_m = float(rng.choice([1.0, 2.5, 5.0, 10.0]))
        clear_m = float(rng.choice([0.5, 5.0, 15.0, 15.0 - 1e-9, 17.5, 30.0, 120.0, 400.0]))
        ref = ndimage.distance_transform_edt(~built) * cell_m - cell_m * np.sqrt(0.5) < clear_m
        np.testing.assert_array_equal(near_buildings(built, cell_m, clear_m), ref)


def test_base_origin_is_the_open_column_nearest_the_grid_origin(presets, small):
    """``city.base: origin`` (the paper's take-off point) against ``centre`` on the same city."""
    cfg = dataclasses.replace(presets["small"], base="origin")
    city = build_city(cfg, 0)
    pd.testing.assert_frame_equal(city.buildings, small.buildings)  # the base never moves a building
    bx, by, bz = city.base_voxel
    assert bz == 0 and (city.grid.occ[: city.band_z[0], by, bx] == FREE).all()
    # the nearest column that keeps base_clearance_m, by brute force over the ground cells
    from scipy import ndimage

    c = cfg.cell_m
    open_ = (ndimage.distance_transform_edt(city.top_z == 0) * c - c * np.sqrt(0.5) >= cfg.base_clearance_m)
    open_ &= city.top_z == 0
    ys, xs = np.nonzero(open_)
    d2 = ((xs + 0.5) * c) ** 2 + ((ys + 0.5) * c) ** 2
    assert (bx, by) == (xs[np.argmin(d2)], ys[np.argmin(d2)])
    cx, cy, _ = small.base_voxel  # the centre base is the one next to the middle of the city
    assert abs(cx * c - cfg.width_m / 2) < 100 and abs(cy * c - cfg.depth_m / 2) < 100 and bx + by < cx + cy
    # an explicit base_xy_m wins over either
    at = build_city(dataclasses.replace(cfg, base_xy_m=[cfg.width_m, cfg.depth_m]), 0)
    assert at.base_voxel[0] > cx and at.base_voxel[1] > cy
    with pytest.raises(ConfigError, match=r"city.base='corner' is not allowed; allowed: origin \| centre"):
        dataclasses.replace(presets["small"], base="corner")
    # the paper's take-off point is one override of the paper experiment, on every city it sweeps
    assert {resolve(compose(["experiment=paper", f"city={n}", "city.base=origin"])).city.base
            for n in presets} == {"origin"}
    assert resolve(compose(["experiment=paper"])).city.base == "centre"


# -- table I/O ------------------------------------------------------------------------------------


@pytest.mark.parametrize("ext", ["parquet", "csv"])
def test_table_round_trip_voxelises_identically(small, tmp_path, ext):
    path = write_buildings(small.buildings, tmp_path / f"b.{ext}")
    back = read_buildings(path)
    pd.testing.assert_frame_equal(back, small.buildings, check_dtype=False)
    assert np.array_equal(back[["x_m", "y_m", "width_m", "depth_m", "height_m"]].to_numpy(),
                          small.buildings[["x_m", "y_m", "width_m", "depth_m", "height_m"]].to_numpy())  # fmt: skip
    assert np.array_equal(voxelise(back, small.cfg).occ, small.grid.occ)
    assert [p.name for p in tmp_path.iterdir()] == [f"b.{ext}"]  # no temporary left behind


def test_write_is_atomic_on_failure(small, tmp_path, monkeypatch):
    def boom(self, *a, **k):
        Path(a[0]).write_bytes(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", boom)
    with pytest.raises(OSError):
        write_buildings(small.buildings, tmp_path / "b.parquet")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "mutate, words",
    [
        (lambda d: d.drop(columns=["height_m"]), ["height_m", "missing"]),
        (lambda d: d.assign(width_m=-3.0), ["width_m", "-3.0"]),
        (lambda d: d.assign(depth_m=0.0), ["depth_m", "0.0"]),
        (lambda d: d.assign(type="castle"), ["type", "castle"]),
        (lambda d: d.assign(x_m="east"), ["x_m", "east"]),
        (lambda d: pd.concat([d, d]), ["id", "duplicate"]),
    ],
)
def test_bad_tables_rejected(tmp_path, mutate, words):
    bad = mutate(one_building())
    with pytest.raises(TableError) as exc:
        validate_buildings(bad)
    for w in words:
        assert w in str(exc.value)
    with pytest.raises(TableError):
        write_buildings(bad, tmp_path / "bad.parquet")
    assert list(tmp_path.iterdir()) == []
    # the same table on disk is rejected on read, naming the column
    raw = tmp_path / "raw.csv"
    bad.to_csv(raw, index=False)
    with pytest.raises(TableError, match=words[0]):
        read_buildings(raw)


def test_bad_extension_and_building_outside_city(tmp_path):
    with pytest.raises(TableError, match=".xlsx"):
        write_buildings(one_building(), tmp_path / "b.xlsx")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(TableError, match="x_m"):
        voxelise(one_building(x_m=135.0), tiny_cfg())
    with pytest.raises(TableError, match="height_m"):
        voxelise(one_building(height_m=41.0), tiny_cfg())


# -- bad configs --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "override, key, value",
    [
        ("city.cell_m=0", "city.cell_m", "0"),
        ("city.cell_m=-5", "city.cell_m", "-5"),
        ("city.width_m=0", "city.width_m", "0"),
        ("city.depth_m=-100", "city.depth_m", "-100"),
        ("city.h_max_m=20", "city.h_max_m", "20"),
        ("city.band_max_m=5", "city.band_max_m", "5"),
    ],
)
def test_bad_city_config_names_key(override, key, value):
    with pytest.raises(ConfigError) as exc:
        resolve(compose(["city=small", override]))
    assert key in str(exc.value) and value in str(exc.value)


def test_preset_that_cannot_fit(presets):
    cfg = dataclasses.asdict(presets["small"])
    cfg["clusters"][0]["lots"] = 5000
    with pytest.raises(ConfigError, match=r"city\.clusters\[0\]\.lots=5000.*cannot fit"):
        CityConfig(**cfg)
    cfg["clusters"][0]["lots"] = 10
    cfg["clusters"][0]["x_m"] = 9000.0
    with pytest.raises(ConfigError, match=r"clusters\[0\]\.x_m"):
        CityConfig(**cfg)


def test_no_fly_box_outside_city():
    box = {"x0_m": 100.0, "x1_m": 200.0, "y0_m": 0.0, "y1_m": 10.0, "z0_m": 0.0, "z1_m": 10.0}
    with pytest.raises(ConfigError, match=r"city\.no_fly\[0\]\.x0_m/x1_m.*outside the city"):
        tiny_cfg(no_fly=[box])
    with pytest.raises(ConfigError, match=r"no_fly\[0\]"):
        resolve(compose(["city=small", "city.no_fly=[{x0_m:0,x1_m:10,y0_m:0,y1_m:10,z0_m:0,z1_m:900}]"]))


def test_cli_bad_input_writes_nothing(tmp_path, capsys):
    out = tmp_path / "o"
    assert city_main(["city=small", "city.cell_m=0", f"out={out}"]) == 2
    assert "city.cell_m" in capsys.readouterr().err
    assert city_main(["city=small", "fire.alpha=0", "fire.beta=0", f"out={out}"]) == 2
    assert "alpha" in capsys.readouterr().err
    assert not out.exists()


# -- determinism ---------------------------------------------------------------------------------


def test_stable_city_codes():
    assert city_code("small") == 1967516179
    assert city_code("dual") == 4292371046
    assert city_code("large") == 1500195262


def test_same_inputs_same_city_and_different_seeds_differ(presets, small):
    again = build_city(presets["small"], 0)
    pd.testing.assert_frame_equal(again.buildings, small.buildings)
    assert np.array_equal(again.grid.occ, small.grid.occ)
    other = build_city(presets["small"], 1)
    assert not other.buildings.equals(small.buildings)
    renamed = build_city(dataclasses.replace(presets["small"], name="small2"), 0)
    assert not renamed.buildings.equals(small.buildings)  # the city type enters the seed


_SCRIPT = """
import hashlib, sys
from uavfire.config import compose, resolve
from uavfire.city import build_city
from uavfire.fire import sample_fires
cfg = resolve(compose(["city=small"]))
city = build_city(cfg.city, 3)
fires = sample_fires(city, cfg.fire, 3, 7.0)
h = hashlib.sha256(city.buildings.to_csv(index=False).encode() + fires.to_csv(index=False).encode()
                   + city.grid.occ.tobytes()).hexdigest()
print(h)
"""


def test_determinism_across_processes(presets):
    from uavfire.fire import sample_fires

    procs = []
    for hashseed in ("0", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": hashseed}
        procs.append(subprocess.Popen([sys.executable, "-c", _SCRIPT], cwd=REPO, env=env, stdout=subprocess.PIPE, text=True))
    outs = [p.communicate(timeout=120)[0].strip() for p in procs]
    assert all(p.returncode == 0 for p in procs)
    import hashlib

    cfg = resolve(compose(["city=small"]))
    city = build_city(cfg.city, 3)
    fires = sample_fires(city, cfg.fire, 3, 7.0)
    here = hashlib.sha256(
        city.buildings.to_csv(index=False).encode() + fires.to_csv(index=False).encode() + city.grid.occ.tobytes()
    ).hexdigest()
    assert outs[0] == outs[1] == here
