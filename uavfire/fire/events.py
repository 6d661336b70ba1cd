"""The fire event stream: a Poisson process over the simulated days (section 5.2.3).

Each event first draws its fire class (section 3.1: a commercial high-rise fire or
a dense-residential fire) with the probabilities ``fire.class_shares``, then a
burning building voxel of that class from P_ign (eq. 3) by inverse CDF over the
class's flattened (building, level) weights, on a facade chosen uniformly among
the four sides. The goal is a free voxel at least ``D_min`` from every building
(eq. 12), inside the altitude band:

- ``facade``: straight out from the middle of that facade at stand-off ``D_min``,
  at the fire's height (the only goal of a commercial high-rise fire);
- ``street`` (residential): further out along the same line, at the fire's height
  or, for a floor below the band, at the band's lowest layer, with a free line to
  the facade and at most ``residential_max_standoff_m`` from the burning voxel;
- ``roof`` (residential): above the facade's roof edge, ``D_min`` over the roof,
  at most ``residential_max_standoff_m`` from the burning voxel.

A draw with no such goal is redrawn within its class, which samples P_ign
restricted to the facades a UAV can serve while keeping the class shares.

Event table columns:

========================= ======= =================================================
column                    dtype   meaning
========================= ======= =================================================
fire_id                   int64   0, 1, ... in time order
time_s                    float64 ignition time from the start of day 0, seconds
building_id               int64   ``id`` of the burning building
fire_x, fire_y, fire_z    int64   the burning facade voxel (a building voxel)
goal_x, goal_y, goal_z    int64   the UAV goal voxel (free, inside the band)
fire_class                str     ``commercial_highrise`` or ``dense_residential``
goal_kind                 str     ``facade``, ``street`` or ``roof``
building_type             str     the burning building's ``type``
building_height_m         float64 its height
fire_height_m             float64 height of the burning voxel's centre above ground
========================= ======= =================================================
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from uavfire.city.model import FIRE_STREAM, scenario_rng
from uavfire.fire.config import FIRE_CLASSES, FireConfig
from uavfire.fire.risk import COMMERCIAL_HIGHRISE, ignition_weights, risk_map
from uavfire.errors import ConfigError
from uavfire.grid import BUILDING, FREE

EVENT_COLUMNS = ["fire_id", "time_s", "building_id", "fire_x", "fire_y", "fire_z", "goal_x", "goal_y", "goal_z",
                 "fire_class", "goal_kind", "building_type", "building_height_m", "fire_height_m"]
GOAL_KINDS = ("facade", "street", "roof")
_FACADE, _STREET, _ROOF = range(len(GOAL_KINDS))
SECONDS_PER_DAY = 86_400.0
#: give up when draws keep landing on facades without a valid stand-off
MAX_ROUNDS = 1000
# sides: east, west, north, south, and the outward normal of each
_EAST, _WEST, _NORTH, _SOUTH = range(4)
_NORMAL = ((1, 0), (-1, 0), (0, 1), (0, -1))


def standoff_cells(standoff_m: float, cell_m: float) -> int:
    """Cells between the facade voxel and the goal voxel, so that the goal centre is >= D_min away.

    The goal centre lies ``(m + 0.5) cell_m`` from the facade voxel's face, and so
    does every voxel outside the ``(2m + 1)^3`` box around the goal: checking that
    box for buildings proves a clearance of at least ``D_min`` (eq. 12).
    """
    return max(0, int(math.ceil(standoff_m / cell_m - 0.5 - 1e-9)))


def _facade(fp: dict, b: np.ndarray, side: np.ndarray, z: np.ndarray, m: int):
    """Fire voxel (facade middle) and goal voxel (m + 1 cells out) of each draw."""
    ix0, ix1, iy0, iy1 = (fp[k][b] for k in ("ix0", "ix1", "iy0", "iy1"))
    xm = (ix0 + ix1 - 1) // 2
    ym = (iy0 + iy1 - 1) // 2
    fx = np.select([side == _EAST, side == _WEST], [ix1 - 1, ix0], xm)
    fy = np.select([side == _NORTH, side == _SOUTH], [iy1 - 1, iy0], ym)
    gx = np.select([side == _EAST, side == _WEST], [ix1 + m, ix0 - 1 - m], xm)
    gy = np.select([side == _NORTH, side == _SOUTH], [iy1 + m, iy0 - 1 - m], ym)
    return np.stack([fx, fy, z], 1), np.stack([gx, gy, z], 1)


def _goal_ok(occ: np.ndarray, g, m: int) -> bool:
    nz, ny, nx = occ.shape
    x, y, z = (int(v) for v in g)
    if not (0 <= x < nx and 0 <= y < ny and 0 <= z < nz) or occ[z, y, x] != FREE:
        return False
    box = occ[max(z - m, 0) : z + m + 1, max(y - m, 0) : y + m + 1, max(x - m, 0) : x + m + 1]
    return not (box == BUILDING).any()


def _residential_goal(occ, f, side: int, roof_z: int, m: int, z_lo: int, z_hi: int, max_cells: float):
    """Goal of a dense-residential fire at facade voxel ``f``: ``(goal, kind)`` or None.

    ``facade`` / ``street``: along the facade's outward normal at level
    ``max(z, z_lo)``, the nearest voxel ``j >= m + 1`` cells out whose
    ``(2m+1)^3`` box holds no building, every voxel between it and the facade free
    (a free line to the facade) and within ``max_cells`` of the burning voxel.
    ``roof``: the facade's roof-edge column ``m`` layers above the roof
    (``roof_z`` is the first layer above it), same box rule and distance bound.
    """
    fx, fy, fz = (int(v) for v in f)
    nz, ny, nx = occ.shape
    dx, dy = _NORMAL[side]
    zs = max(fz, z_lo)
    if zs <= z_hi:
        for j in range(1, int(max_cells) + 1):
            x, y = fx + j * dx, fy + j * dy
            if j * j + (zs - fz) ** 2 > max_cells * max_cells + 1e-9:
                break
            if not (0 <= x < nx and 0 <= y < ny) or occ[zs, y, x] != FREE:
                break  # the line to the facade is blocked (or leaves the grid)
            if j >= m + 1 and _goal_ok(occ, (x, y, zs), m):
                return (x, y, zs), (_FACADE if j == m + 1 and zs == fz else _STREET)
    zr = max(roof_z + m, z_lo)
    if zr <= z_hi and abs(zr - fz) <= max_cells + 1e-9 and _goal_ok(occ, (fx, fy, zr), m):
        return (fx, fy, zr), _ROOF
    return None


def _class_of(u: np.ndarray, shares) -> np.ndarray:
    """Fire class index of each uniform ``u`` in [0, 1) (inverse CDF of the shares)."""
    cum = np.cumsum(shares)
    return np.minimum(np.searchsorted(cum / cum[-1], u, side="right"), len(shares) - 1)


def sample_fires(city, cfg: FireConfig, seed: int, days: float) -> pd.DataFrame:
    """Sample the fire events of ``days`` simulated days.

    Parameters
    ----------
    city : uavfire.city.City
    cfg : FireConfig
    seed : int
        Scenario seed; with ``city.city_type`` it seeds the fire stream (a child
        of the scenario SeedSequence separate from the city's).
    days : float
        Simulated period (the paper: 7 days).

    Returns
    -------
    DataFrame
        The event table (module docstring), sorted by ``time_s``.

    Notes
    -----
    Counts are Poisson with mean ``rate_per_day[city type] * days``, times
    uniform over the period (a homogeneous Poisson process); classes follow
    ``class_shares`` (a class without any suitable voxel in this city gets none,
    its share going to the other), locations within a class follow P_ign (eq. 3) =
    P_base (eq. 4) * f_h (eq. 5). The draws come in a fixed order (count, times,
    classes, then rounds of locations), so the stream depends only on (city type,
    seed) and the fire config.
    """
    if not (isinstance(days, (int, float)) and math.isfinite(days) and days > 0):
        raise ConfigError(f"days={days!r} is not allowed; must be > 0")
    cfg.check_period(city.city_type, days)
    rate = cfg.rate_for(city.city_type)
    rng = scenario_rng(city.city_type, seed, FIRE_STREAM)
    risk = risk_map(city, cfg)
    bidx, levels, W = ignition_weights(city, risk)
    row_class = risk.fire_class[bidx]
    n_cls = len(FIRE_CLASSES)
    cdfs = [np.cumsum(np.where((row_class == c)[:, None], W, 0.0).ravel()) for c in range(n_cls)]
    totals = np.array([cdf[-1] if cdf.size else 0.0 for cdf in cdfs])
    shares = np.where(totals > 0, cfg.shares(), 0.0)
    if not shares.sum() > 0:
        # an input error found only once the city exists: still a ConfigError naming the keys
        raise ConfigError(
            f"fire.commercial_min_height_m={cfg.commercial_min_height_m!r} / fire.dense_min_b={cfg.dense_min_b!r} / "
            f"fire.class_shares={dict(cfg.class_shares)!r}: city {city.city_type!r} has no rescue-suitable building "
            f"voxel in a class with a share > 0 (commercial taller than {cfg.commercial_min_height_m} m burning at "
            f"least that high inside the band, or residential with B >= {cfg.dense_min_b} within "
            f"fire.residential_max_standoff_m={cfg.residential_max_standoff_m} m of the band between "
            f"city.band_min_m={city.cfg.band_min_m} and city.band_max_m={city.cfg.band_max_m}); lower the thresholds, "
            "widen the band or change the shares"
        )

    n = int(rng.poisson(rate * days))
    time_s = np.sort(rng.uniform(0.0, days * SECONDS_PER_DAY, n))
    cls = _class_of(rng.random(n), shares)
    m = standoff_cells(cfg.standoff_m, city.cfg.cell_m)
    max_cells = cfg.residential_max_standoff_m / city.cfg.cell_m
    z_lo, z_hi = city.band_z
    occ = city.grid.occ
    fp = city.footprints
    n_lev = len(levels)
    fire = np.zeros((n, 3), dtype=np.int64)
    goal = np.zeros((n, 3), dtype=np.int64)
    bld = np.zeros(n, dtype=np.int64)
    kind = np.zeros(n, dtype=np.int64)
    pending = np.arange(n)
    for _ in range(MAX_ROUNDS):
        if pending.size == 0:
            break
        k = len(pending)
        u = rng.random(k)
        flat = np.zeros(k, dtype=np.int64)
        for c in range(n_cls):
            sel = cls[pending] == c
            if sel.any():
                flat[sel] = np.minimum(np.searchsorted(cdfs[c], u[sel] * totals[c], side="right"), cdfs[c].size - 1)
        b = bidx[flat // n_lev]
        z = levels[flat % n_lev]
        side = rng.integers(0, 4, k)
        f, g = _facade(fp, b, side, z, m)
        ok = np.zeros(k, dtype=bool)
        kd = np.zeros(k, dtype=np.int64)
        for i in range(k):
            if cls[pending[i]] == COMMERCIAL_HIGHRISE:
                ok[i] = _goal_ok(occ, g[i], m)
                continue
            found = _residential_goal(occ, f[i], int(side[i]), int(fp["iz1"][b[i]]), m, z_lo, z_hi, max_cells)
            if found is not None:
                g[i], kd[i] = found
                ok[i] = True
        done = pending[ok]
        fire[done], goal[done], bld[done], kind[done] = f[ok], g[ok], b[ok], kd[ok]
        pending = pending[~ok]
    else:
        if pending.size:
            raise ConfigError(
                f"fire.standoff_m={cfg.standoff_m!r} is not allowed for city {city.city_type!r}: no free stand-off "
                f"voxel {cfg.standoff_m} m from a facade was found for {pending.size} fires after {MAX_ROUNDS} rounds; "
                "give a smaller stand-off"
            )
    b = city.buildings
    ids = b["id"].to_numpy()
    return pd.DataFrame(
        {
            "fire_id": np.arange(n, dtype=np.int64),
            "time_s": time_s,
            "building_id": ids[bld].astype(np.int64),
            "fire_x": fire[:, 0],
            "fire_y": fire[:, 1],
            "fire_z": fire[:, 2],
            "goal_x": goal[:, 0],
            "goal_y": goal[:, 1],
            "goal_z": goal[:, 2],
            "fire_class": np.asarray(FIRE_CLASSES, dtype=object)[cls] if n else np.zeros(0, dtype=object),
            "goal_kind": np.asarray(GOAL_KINDS, dtype=object)[kind] if n else np.zeros(0, dtype=object),
            "building_type": b["type"].to_numpy(dtype=object)[bld] if n else np.zeros(0, dtype=object),
            "building_height_m": b["height_m"].to_numpy(dtype=np.float64)[bld],
            "fire_height_m": city.grid.origin_m[2] + (fire[:, 2] + 0.5) * city.cfg.cell_m,
        }
    )
