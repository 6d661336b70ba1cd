"""Geo-reference (uavfire.geo): world metres <-> WGS84, checked against an independent geodesic.

The reference is Vincenty's direct and inverse formulae as pymap3d implements them in
pure Python (no PROJ): a point at world ``(x, y)`` must lie at geodesic distance
``hypot(x, y)`` and azimuth ``atan2(x, y)`` from the origin (the frame's definition).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymap3d import vincenty

from uavfire.config import ConfigError, compose, resolve
from uavfire.geo import DEFAULT_ORIGIN, GeoFrame

# a spread of origins: Helsinki, the default (southern hemisphere), the equator at the
# prime meridian, beside the antimeridian, and near the pole
ORIGINS = [(60.1633, 24.9334, 12.0), DEFAULT_ORIGIN, (0.0, 0.0, 0.0), (-12.5, 179.99, 3.0), (84.0, -40.0, 100.0)]


@pytest.mark.parametrize("origin", ORIGINS)
def test_points_within_10_km_match_vincenty_to_a_decimetre(origin):
    frame = GeoFrame(*origin)
    lat0, lon0, _ = origin
    worst = 0.0
    for r_m in (100.0, 1_000.0, 5_000.0, 10_000.0):
        for az_deg in range(0, 360, 30):
            x, y = r_m * math.sin(math.radians(az_deg)), r_m * math.cos(math.radians(az_deg))
            lat, lon, alt = frame.to_wgs84(x, y, 40.0)
            ref_lat, ref_lon = vincenty.vreckon(lat0, lon0, r_m, az_deg)
            err_m, _ = vincenty.vdist(float(lat), float(lon), float(ref_lat), float(ref_lon))
            worst = max(worst, float(err_m))
            assert alt == pytest.approx(origin[2] + 40.0)
    assert worst < 0.1, f"worst horizontal error {worst:.4f} m over 10 km"


def test_known_point_on_the_equator():
    # along the equator the geodesic is the equator: 10 km east is 10 km / a radians of longitude
    lat, lon, _ = GeoFrame(0.0, 0.0).to_wgs84(10_000.0, 0.0)
    assert float(lat) == pytest.approx(0.0, abs=1e-12)
    assert float(lon) == pytest.approx(math.degrees(10_000.0 / 6_378_137.0), abs=1e-9)  # 1e-9 deg = 0.1 mm


def test_round_trip_is_exact_to_a_millimetre():
    frame = GeoFrame(*ORIGINS[0])
    rng = np.random.default_rng(0)
    x, y, z = rng.uniform(-10_000, 10_000, 200), rng.uniform(-10_000, 10_000, 200), rng.uniform(0, 300, 200)
    back = frame.from_wgs84(*frame.to_wgs84(x, y, z))
    for a, b in zip(back, (x, y, z)):
        assert np.abs(a - b).max() < 1e-3


def test_city_origin_defaults_to_the_documented_point_and_is_configurable():
    cfg = resolve(compose(["city=small"])).city
    assert (cfg.origin_lat_deg, cfg.origin_lon_deg, cfg.origin_alt_m) == DEFAULT_ORIGIN
    cfg = resolve(compose(["city=small", "city.origin_lat_deg=60.2", "city.origin_lon_deg=24.9"])).city
    frame = GeoFrame.of(cfg)
    assert (frame.lat_deg, frame.lon_deg) == (60.2, 24.9)
    assert float(frame.to_wgs84(0.0, 0.0)[0]) == pytest.approx(60.2, abs=1e-12)


@pytest.mark.parametrize("key,value", [("origin_lat_deg", 90.5), ("origin_lat_deg", -91.0), ("origin_lon_deg", 180.01),
                                       ("origin_lon_deg", -200.0), ("origin_lat_deg", float("nan")),
                                       ("origin_alt_m", 1e6)])
def test_an_origin_off_the_earth_is_refused_naming_the_key(key, value):
    with pytest.raises(ConfigError, match=f"city.{key}"):
        resolve(compose(["city=small", f"city.{key}={value}"]))
    with pytest.raises(ConfigError, match=key):
        kw = {"lat_deg": 0.0, "lon_deg": 0.0, "alt_m": 0.0, key.replace("origin_", ""): value}
        GeoFrame(**kw)


def test_the_poles_and_the_antimeridian_are_allowed():
    for lat, lon in ((90.0, 0.0), (-90.0, 180.0), (0.0, -180.0)):
        lat1, lon1, _ = GeoFrame(lat, lon).to_wgs84(0.0, 0.0)
        assert abs(float(lat1) - lat) < 1e-9
