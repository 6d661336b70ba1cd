"""Fire model: f_h (eq. 5), P_base (eq. 4), suitability, the Poisson event stream, bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from uavfire.city import build_city
from uavfire.config import compose, resolve
from uavfire.errors import ConfigError
from uavfire.fire import EVENT_COLUMNS, FireConfig, f_h, ignition_weights, risk_map, sample_fires, standoff_cells
from uavfire.grid import BUILDING, FREE
from uavfire.validity import clearance_m


@pytest.fixture(scope="module")
def cfg():
    return resolve(compose(["city=small"]))


@pytest.fixture(scope="module")
def city(cfg):
    return build_city(cfg.city, 0)


@pytest.fixture(scope="module")
def fires(city, cfg):
    return sample_fires(city, cfg.fire, 0, 7.0)


# -- eq. 5 ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "z, expect",
    [
        (100.0, 1.0),
        (80.0, math.exp(-400.0 / 200.0)),
        (110.0, math.exp(-100.0 / 200.0)),
        (79.0, 1.0 / (1.0 + 0.2 * 64.0**2)),
        (15.0, 1.0),
        (12.5, 1.0 / (1.0 + 0.2 * 2.5**2)),
        (0.0, 1.0 / 46.0),
    ],
)
def test_f_h_is_eq5(z, expect):
    assert f_h(z) == pytest.approx(expect, rel=1e-12)


def test_f_h_vectorised_and_discontinuous_at_80():
    z = np.array([12.5, 17.5, 82.5, 97.5])
    assert np.allclose(f_h(z), [1 / (1 + 0.2 * 2.5**2), 1 / (1 + 0.2 * 2.5**2), math.exp(-17.5**2 / 200), math.exp(-2.5**2 / 200)])
    assert f_h(80.0) > 100 * f_h(79.999)


# -- eq. 4 ---------------------------------------------------------------------------------------


def test_p_base_normalised_and_fields_in_range(city, cfg):
    r = risk_map(city, cfg.fire)
    c = city.cfg.cell_m
    assert r.p_base.shape == city.top_z.shape
    assert r.p_base.sum() * c * c == pytest.approx(1.0, rel=1e-9)
    assert r.B.min() >= 0 and r.B.max() <= 1 and r.N.max() == pytest.approx(1.0)
    # eq. 4 by hand at one cell
    raw = cfg.fire.alpha * r.B + cfg.fire.beta * r.N
    assert r.p_base[100, 200] == pytest.approx(raw[100, 200] / (raw.sum() * c * c))
    # B is the built fraction of ground: high in the commercial core, zero in open country
    assert r.B[0, 0] == 0.0 and r.B[city.top_z.shape[0] // 2, city.top_z.shape[1] // 2] > 0.1


def test_building_density_is_the_window_mean(city):
    """B (eq. 4) is scipy's constant-mode uniform filter of the built map, exactly the count
    of built cells in each window over the window's area (outside the city unbuilt)."""
    from scipy import ndimage

    from uavfire.fire.risk import building_density

    rng = np.random.default_rng(3)
    maps = [city.top_z] + [(rng.random((int(ny), int(nx))) < 0.3) * 7 for ny, nx in rng.integers(1, 40, (20, 2))]
    for top in maps:
        for cell_m, radius_m in ((5.0, 50.0), (5.0, 5.0), (2.0, 13.0), (10.0, 1.0)):
            b = building_density(top, cell_m, radius_m)
            r = max(1, int(round(radius_m / cell_m)))
            ref = ndimage.uniform_filter((top > 0).astype(np.float64), size=2 * r + 1, mode="constant")
            np.testing.assert_allclose(b, ref, rtol=0, atol=1e-14)
            assert b.dtype == np.float64 and b.min() >= 0.0 and b.max() <= 1.0
            y, x = rng.integers(top.shape[0]), rng.integers(top.shape[1])  # one window by hand
            win = (top > 0)[max(0, y - r):y + r + 1, max(0, x - r):x + r + 1]
            assert b[y, x] == win.sum() / (2 * r + 1) ** 2


def test_alpha_beta_weights(city, cfg):
    only_b = risk_map(city, dataclasses.replace(cfg.fire, alpha=1.0, beta=0.0))
    only_n = risk_map(city, dataclasses.replace(cfg.fire, alpha=0.0, beta=1.0))
    c2 = city.cfg.cell_m**2
    assert np.allclose(only_b.p_base, only_b.B / (only_b.B.sum() * c2))
    assert np.allclose(only_n.p_base, only_n.N / (only_n.N.sum() * c2))


def test_suitable_buildings_rule(city, cfg):
    r = risk_map(city, cfg.fire)
    b = city.buildings
    comm = b["type"].to_numpy() == "commercial"
    h = b["height_m"].to_numpy()
    assert np.array_equal(r.suitable[comm], h[comm] > 80.0)
    assert np.array_equal(r.suitable[~comm], r.b_at[~comm] >= cfg.fire.dense_min_b)
    assert r.suitable[comm].any() and r.suitable[~comm].any() and not r.suitable.all()


def test_ignition_weights_are_eq3(city, cfg):
    r = risk_map(city, cfg.fire)
    bidx, levels, W = ignition_weights(city, r)
    z_lo, z_hi = city.band_z
    assert levels[0] == 0 and levels[-1] == z_hi
    z_m = (levels + 0.5) * city.cfg.cell_m
    cls = r.fire_class[bidx]
    reach = int(cfg.fire.residential_max_standoff_m // city.cfg.cell_m)
    for c in (0, 1):  # the heaviest building of each class, by eq. 3 and the class's floors
        i = int(np.argmax(np.where(cls == c, W.sum(axis=1), -1.0)))
        top = city.footprints["iz1"][bidx[i]]
        floors = (levels >= z_lo) & (z_m >= cfg.fire.commercial_min_height_m) if c == 0 else levels >= z_lo - reach
        expect = np.where((levels < top) & floors, r.mass[bidx[i]] * f_h(z_m), 0.0)
        assert np.allclose(W[i], expect) and expect.sum() > 0
    assert np.array_equal(cls == 0, city.buildings["type"].to_numpy()[bidx] == "commercial")


# -- events --------------------------------------------------------------------------------------


def test_event_table_schema(fires):
    assert list(fires.columns) == EVENT_COLUMNS
    assert len(fires) > 0
    assert (np.diff(fires["time_s"]) >= 0).all()
    assert fires["time_s"].min() >= 0 and fires["time_s"].max() <= 7 * 86400
    assert np.array_equal(fires["fire_id"], np.arange(len(fires)))


def test_fires_only_on_suitable_buildings(city, cfg):
    ev = sample_fires(city, cfg.fire, 0, 60.0)  # more events, same rules
    r = risk_map(city, cfg.fire)
    row = pd.Index(city.buildings["id"]).get_indexer(ev["building_id"])
    assert (row >= 0).all() and r.suitable[row].all()
    # the fire voxel is a voxel of that building
    fp = city.footprints
    fx, fy, fz = ev["fire_x"].to_numpy(), ev["fire_y"].to_numpy(), ev["fire_z"].to_numpy()
    assert ((fp["ix0"][row] <= fx) & (fx < fp["ix1"][row]) & (fp["iy0"][row] <= fy) & (fy < fp["iy1"][row])).all()
    assert (fz < fp["iz1"][row]).all()
    assert (city.grid.occ[fz, fy, fx] == BUILDING).all()
    # commercial high-rise fires burn above ladder reach, around 100 m (eq. 5); residential ones low
    t = city.buildings["type"].to_numpy()[row]
    z_m = (fz + 0.5) * city.cfg.cell_m
    assert np.array_equal(ev["fire_z"], fz) and np.allclose(ev["fire_height_m"], z_m)
    comm = t == "commercial"
    assert (ev["fire_class"].to_numpy()[comm] == "commercial_highrise").all()
    assert (ev["fire_class"].to_numpy()[~comm] == "dense_residential").all()
    assert (z_m[comm] >= 80).all() and (np.abs(z_m[comm] - 100) <= 30).all()
    assert (ev["building_height_m"].to_numpy()[comm] > 80).all()
    assert (z_m[~comm] < 30).mean() > 0.75  # eq. 5 peaks at 15 m (and again at 100 m: residential towers)
    assert (ev["building_type"].to_numpy() == t).all()
    assert np.allclose(ev["building_height_m"], city.buildings["height_m"].to_numpy()[row])


_NORMALS = {(1, 0), (-1, 0), (0, 1), (0, -1)}


def test_goals_free_in_band_at_standoff(city, cfg):
    ev = sample_fires(city, cfg.fire, 1, 60.0)
    z_lo, z_hi = city.band_z
    g = ev[["goal_x", "goal_y", "goal_z"]].to_numpy()
    f = ev[["fire_x", "fire_y", "fire_z"]].to_numpy()
    assert ((g[:, 2] >= z_lo) & (g[:, 2] <= z_hi)).all()
    for v in g:
        assert city.grid.is_free(tuple(v))
    d_min = cfg.fire.standoff_m
    m = standoff_cells(d_min, city.cfg.cell_m)
    pts = city.grid.voxel_to_world(g)
    for p in pts:
        assert clearance_m(city.grid, p, 3 * d_min) >= d_min
    kind = ev["goal_kind"].to_numpy()
    assert set(kind) <= {"facade", "street", "roof"}
    assert (kind[ev["fire_class"] == "commercial_highrise"] == "facade").all()
    # facade: straight out from the facade at the fire's height, by m + 1 cells
    fa = kind == "facade"
    diff = np.abs(g[fa, :2] - f[fa, :2])
    assert ((diff.max(axis=1) == m + 1) & (diff.min(axis=1) == 0)).all() and (g[fa, 2] == f[fa, 2]).all()
    # street: further out on the facade's normal, at the fire's height or the band's floor, with a
    # free line to the facade; roof: over the facade voxel's column, D_min above the roof
    occ = city.grid.occ
    row = pd.Index(city.buildings["id"]).get_indexer(ev["building_id"])
    reach_m = cfg.fire.residential_max_standoff_m
    for i in np.flatnonzero(~fa):
        d = g[i] - f[i]
        assert np.linalg.norm(d) * city.cfg.cell_m <= reach_m + 1e-9
        if kind[i] == "street":
            j = int(np.abs(d[:2]).max())
            step = tuple(int(v) for v in np.sign(d[:2]))
            assert step in _NORMALS and j >= m + 1 and (j > m + 1 or g[i, 2] != f[i, 2])
            assert g[i, 2] == max(f[i, 2], z_lo)
            assert all(occ[g[i, 2], f[i, 1] + k * step[1], f[i, 0] + k * step[0]] == FREE for k in range(1, j + 1))
        else:
            assert tuple(g[i, :2]) == tuple(f[i, :2])
            assert g[i, 2] == max(city.footprints["iz1"][row[i]] + m, z_lo)


def test_class_shares_are_honoured(city, cfg):
    days = 150.0  # ~300 fires
    for share in (0.2, 0.5, 0.85):
        fc = dataclasses.replace(cfg.fire, class_shares={"commercial_highrise": share, "dense_residential": 1 - share})
        ev = sample_fires(city, fc, 4, days)
        k = int((ev["fire_class"] == "commercial_highrise").sum())
        assert stats.binomtest(k, len(ev), share).pvalue > 1e-3, (share, k, len(ev))
    only = sample_fires(city, dataclasses.replace(cfg.fire, class_shares={"commercial_highrise": 0.0,
                                                                          "dense_residential": 1.0}), 4, 20.0)
    assert len(only) > 0 and (only["fire_class"] == "dense_residential").all()
    # the classes change where fires burn, never how many or when (the Poisson draws come first)
    ref = sample_fires(city, cfg.fire, 4, 20.0)
    assert np.array_equal(only["time_s"], ref["time_s"])


def test_a_class_the_city_lacks_gets_no_fire(city, cfg):
    # no commercial tower is 10 km tall: every fire is residential, whatever the shares say
    fc = dataclasses.replace(cfg.fire, commercial_min_height_m=1e4)
    ev = sample_fires(city, fc, 0, 14.0)
    assert len(ev) > 0 and (ev["fire_class"] == "dense_residential").all()


def test_low_rise_residential_fires_are_present(city, cfg):
    """The dense-residential class is not lost to the stand-off redraw: low houses burn too,
    served from the street or above the roof where their facade faces a neighbour."""
    ev = sample_fires(city, cfg.fire, 5, 60.0)
    res = ev[ev["fire_class"] == "dense_residential"]
    low = res[res["building_height_m"] < 30.0]
    assert len(res) > 0.35 * len(ev)  # default share 0.5
    assert len(low) > 0.3 * len(res)
    assert set(low["building_type"]) >= {"single_storey", "villa"}
    assert {"roof", "facade"} <= set(low["goal_kind"])
    # without the street and roof goals most of these fires would have no goal: the facade
    # stand-off of a low house is free for a minority of its facades
    assert (low["goal_kind"] != "facade").mean() > 0.2


def test_event_counts_follow_poisson_rate(city, cfg):
    rate = cfg.fire.rate_for("small")
    days = 500.0
    ev = sample_fires(city, cfg.fire, 2, days)
    lam = rate * days
    assert abs(len(ev) - lam) < 4 * math.sqrt(lam)
    # homogeneous process: times uniform over the period, exponential gaps
    t = ev["time_s"].to_numpy()
    assert stats.kstest(t, stats.uniform(0, days * 86400).cdf).pvalue > 1e-3
    # counts of many 7-day periods: mean and variance both ~ 7 * rate (Poisson dispersion)
    weeks = np.bincount((t // (7 * 86400)).astype(int), minlength=int(days // 7))[: int(days // 7)]
    assert abs(weeks.mean() - 7 * rate) < 4 * math.sqrt(7 * rate / len(weeks))
    assert 0.6 < weeks.var(ddof=1) / weeks.mean() < 1.6


def test_rate_per_city_type(city, cfg):
    hi = dataclasses.replace(cfg.fire, rate_per_day={"small": 40.0})
    assert abs(len(sample_fires(city, hi, 0, 7.0)) - 280) < 4 * math.sqrt(280)
    other = dataclasses.replace(cfg.fire, rate_per_day={"dual": 1.0}, default_rate_per_day=20.0)
    assert other.rate_for("small") == 20.0


def test_fire_stream_deterministic_and_separate_from_city(city, cfg, fires):
    again = sample_fires(city, cfg.fire, 0, 7.0)
    pd.testing.assert_frame_equal(again, fires)
    assert not sample_fires(city, cfg.fire, 1, 7.0).equals(fires)
    # changing fire settings and sampling fires never changes the city
    before = city.buildings.copy()
    sample_fires(city, dataclasses.replace(cfg.fire, alpha=3.0), 0, 7.0)
    rebuilt = build_city(cfg.city, 0)
    pd.testing.assert_frame_equal(rebuilt.buildings, before)
    assert np.array_equal(rebuilt.grid.occ, city.grid.occ)
    # the same counts and times whatever alpha is (the Poisson draws come first)
    other = sample_fires(city, dataclasses.replace(cfg.fire, alpha=3.0), 0, 7.0)
    assert np.array_equal(other["time_s"], fires["time_s"])


# -- bad input -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "overrides, key, value",
    [
        (["fire.alpha=0", "fire.beta=0"], "fire.alpha/beta", "(0.0, 0.0)"),
        (["fire.alpha=-1"], "fire.alpha", "-1"),
        (["fire.rate_per_day.small=0"], "fire.rate_per_day.small", "0"),
        (["fire.rate_per_day.large=-2"], "fire.rate_per_day.large", "-2"),
        (["fire.default_rate_per_day=0"], "fire.default_rate_per_day", "0"),
        (["fire.standoff_m=0"], "fire.standoff_m", "0"),
        (["fire.dense_min_b=1.5"], "fire.dense_min_b", "1.5"),
        (["fire.class_shares.commercial_highrise=0.7"], "fire.class_shares", "sum to 1.2"),
        (["fire.class_shares.commercial_highrise=-0.5", "fire.class_shares.dense_residential=1.5"],
         "fire.class_shares.commercial_highrise", "-0.5"),
        (["+fire.class_shares.office=0"], "fire.class_shares", "'office'"),
        (["fire.residential_max_standoff_m=5"], "fire.residential_max_standoff_m", "5"),
    ],
)
def test_bad_fire_config_names_key(overrides, key, value):
    with pytest.raises(ConfigError) as exc:
        resolve(compose(["city=small", *overrides]))
    assert key in str(exc.value) and value in str(exc.value)


def test_bad_days_and_no_suitable_buildings(city, cfg):
    with pytest.raises(ValueError, match="days=0"):
        sample_fires(city, cfg.fire, 0, 0)
    with pytest.raises(ValueError, match="days=-1"):
        sample_fires(city, cfg.fire, 0, -1.0)
    none = dataclasses.replace(cfg.fire, commercial_min_height_m=1e4, dense_min_b=1.0)
    with pytest.raises(ValueError, match="no rescue-suitable"):
        sample_fires(city, none, 0, 7.0)


def test_fire_config_direct():
    with pytest.raises(ConfigError, match="alpha = beta = 0"):
        FireConfig(alpha=0.0, beta=0.0)
    assert FireConfig().rate_for("large") == 6.0
