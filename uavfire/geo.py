"""Geo-reference: a city's local east-north-up frame and WGS84 (docs/export.md "Geo-reference").

Every city has an origin: the WGS84 latitude and longitude of its grid point
``(0, 0, 0)`` (the south-west corner of the grid, on the ground) and the ground's
altitude above mean sea level there. The city's world frame (x east, y north, z up,
metres; docs/model.md "Grid and moves") is tied to the Earth by

- **horizontal**: the azimuthal equidistant projection centred on the origin
  (PROJ ``aeqd`` on the WGS84 ellipsoid, through pyproj): a point at ``(x, y)`` lies
  at geodesic distance ``hypot(x, y)`` from the origin, at azimuth
  ``atan2(x, y)`` from true north. Over a 10 km city the scale error is below
  1e-6 (1 cm);
- **vertical**: ``z`` is height above the origin's ground, so altitude AMSL is
  ``origin_alt_m + z`` and the altitude relative to a home on the ground is ``z``.

The vertical is deliberately not the tangent plane's: the voxel grid is flat, and a
grid layer is flown at one altitude (a UAV holding a relative altitude follows the
Earth's curve). A strict topocentric ENU frame would put a point 10 km out 7.8 m
higher (``d^2 / 2R``) than the layer it was planned in.

Only pyproj (PROJ) does projection arithmetic here; tests check it against an
independent geodesic (Vincenty's direct formula) to < 0.1 m over 10 km.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from uavfire.errors import check_range

if TYPE_CHECKING:
    from pyproj import Transformer

#: The default origin ``(lat_deg, lon_deg, alt_m)`` of a Monte Carlo city: ArduPilot
#: SITL's default home (the Canberra Model Aircraft Club field), so an exported
#: mission loads in a stock SITL / QGroundControl set-up without moving home.
DEFAULT_ORIGIN = (-35.363261, 149.165230, 584.0)
#: Allowed ground altitudes AMSL, metres: the Dead Sea shore to above any city.
ALT_RANGE_M = (-500.0, 9000.0)


def check_origin(lat_deg, lon_deg, alt_m, key: str = "city") -> None:
    """Raise :class:`uavfire.errors.ConfigError` unless the origin is a point on Earth.

    Latitude in [-90, 90] deg, longitude in [-180, 180] deg, ground altitude in
    :data:`ALT_RANGE_M`; ``key`` prefixes the names in the message.
    """
    check_range(f"{key}.origin_lat_deg", lat_deg, -90.0, 90.0)
    check_range(f"{key}.origin_lon_deg", lon_deg, -180.0, 180.0)
    check_range(f"{key}.origin_alt_m", alt_m, *ALT_RANGE_M)


@dataclass(frozen=True)
class GeoFrame:
    """The local frame of one city: world metres <-> WGS84.

    Parameters
    ----------
    lat_deg, lon_deg : float
        WGS84 position of grid point ``(0, 0, 0)``.
    alt_m : float
        Ground altitude above mean sea level at the origin, metres.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    _fwd: Transformer = field(init=False, repr=False, compare=False)
    _inv: Transformer = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        # pyproj (0.1-0.2 s to import) only when a frame is built: a Monte Carlo city's run
        # imports this module for its origin checks and never projects (the cold start)
        from pyproj import CRS, Transformer

        check_origin(self.lat_deg, self.lon_deg, self.alt_m)
        for key in ("lat_deg", "lon_deg", "alt_m"):  # numpy scalars print as np.float64(...)
            object.__setattr__(self, key, float(getattr(self, key)))
        local = CRS.from_proj4(f"+proj=aeqd +lat_0={self.lat_deg!r} +lon_0={self.lon_deg!r} +x_0=0 +y_0=0 "
                               "+ellps=WGS84 +units=m +no_defs")
        wgs84 = CRS.from_epsg(4326)
        # always_xy: (lon, lat) and (x east, y north), whatever the CRS's axis order
        object.__setattr__(self, "_fwd", Transformer.from_crs(local, wgs84, always_xy=True))
        object.__setattr__(self, "_inv", Transformer.from_crs(wgs84, local, always_xy=True))

    @classmethod
    def of(cls, cfg) -> "GeoFrame":
        """The frame of a city config (any object with ``origin_lat_deg``, ``origin_lon_deg``, ``origin_alt_m``)."""
        return cls(float(cfg.origin_lat_deg), float(cfg.origin_lon_deg), float(cfg.origin_alt_m))

    def to_wgs84(self, x_m, y_m, z_m=0.0):
        """World metres to ``(lat_deg, lon_deg, alt_amsl_m)`` arrays."""
        x = np.asarray(x_m, dtype=np.float64)
        y = np.asarray(y_m, dtype=np.float64)
        lon, lat = self._fwd.transform(x, y, errcheck=True)
        return np.asarray(lat), np.asarray(lon), self.alt_m + np.asarray(z_m, dtype=np.float64)

    def from_wgs84(self, lat_deg, lon_deg, alt_m=None):
        """``(lat, lon[, alt AMSL])`` to world metres ``(x_m, y_m, z_m)``; z is 0 without ``alt_m``."""
        lat = np.asarray(lat_deg, dtype=np.float64)
        lon = np.asarray(lon_deg, dtype=np.float64)
        x, y = self._inv.transform(lon, lat, errcheck=True)
        z = np.zeros_like(np.asarray(x)) if alt_m is None else np.asarray(alt_m, dtype=np.float64) - self.alt_m
        return np.asarray(x), np.asarray(y), z
