"""The fire event stream: a Poisson process over the simulated days (section 5.2.3).

Each event is a burning building voxel, drawn from P_ign (eq. 3) by inverse CDF
over the flattened (building, band level) weights, on a facade chosen uniformly
among the four sides; the goal is the voxel straight out from the middle of that
facade at stand-off ``D_min``, at the fire's height. A draw whose goal is not a
valid stand-off (outside the grid, not free, or nearer than ``D_min`` to any
building voxel) is redrawn, which samples P_ign restricted to the facades a UAV
can serve.

Event table columns:

========================= ======= =================================================
column                    dtype   meaning
========================= ======= =================================================
fire_id                   int64   0, 1, ... in time order
time_s                    float64 ignition time from the start of day 0, seconds
building_id               int64   ``id`` of the burning building
fire_x, fire_y, fire_z    int64   the burning facade voxel (a building voxel)
goal_x, goal_y, goal_z    int64   the UAV goal voxel (free, inside the band)
========================= ======= =================================================
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from uavfire.city.model import FIRE_STREAM, scenario_rng
from uavfire.fire.config import FireConfig
from uavfire.fire.risk import ignition_weights, risk_map
from uavfire.errors import ConfigError
from uavfire.grid import BUILDING, FREE

EVENT_COLUMNS = ["fire_id", "time_s", "building_id", "fire_x", "fire_y", "fire_z", "goal_x", "goal_y", "goal_z"]
SECONDS_PER_DAY = 86_400.0
#: give up when draws keep landing on facades without a valid stand-off
MAX_ROUNDS = 1000
# sides: east, west, north, south
_EAST, _WEST, _NORTH, _SOUTH = range(4)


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
    uniform over the period (a homogeneous Poisson process); locations follow
    P_ign (eq. 3) = P_base (eq. 4) * f_h (eq. 5).
    """
    if not (isinstance(days, (int, float)) and math.isfinite(days) and days > 0):
        raise ConfigError(f"days={days!r} is not allowed; must be > 0")
    cfg.check_period(city.city_type, days)
    rate = cfg.rate_for(city.city_type)
    rng = scenario_rng(city.city_type, seed, FIRE_STREAM)
    risk = risk_map(city, cfg)
    bidx, levels, W = ignition_weights(city, risk)
    cdf = np.cumsum(W.ravel())
    total = cdf[-1] if cdf.size else 0.0
    if not total > 0:
        # an input error found only once the city exists: still a ConfigError naming the keys
        raise ConfigError(
            f"fire.commercial_min_height_m={cfg.commercial_min_height_m!r} / fire.dense_min_b={cfg.dense_min_b!r}: "
            f"city {city.city_type!r} has no rescue-suitable building voxel inside the band "
            f"(commercial taller than {cfg.commercial_min_height_m} m or residential with B >= {cfg.dense_min_b}, "
            f"between city.band_min_m={city.cfg.band_min_m} and city.band_max_m={city.cfg.band_max_m}); "
            "lower the thresholds or widen the band"
        )

    n = int(rng.poisson(rate * days))
    time_s = np.sort(rng.uniform(0.0, days * SECONDS_PER_DAY, n))
    m = standoff_cells(cfg.standoff_m, city.cfg.cell_m)
    occ = city.grid.occ
    n_lev = len(levels)
    fire = np.zeros((n, 3), dtype=np.int64)
    goal = np.zeros((n, 3), dtype=np.int64)
    bld = np.zeros(n, dtype=np.int64)
    pending = np.arange(n)
    for _ in range(MAX_ROUNDS):
        if pending.size == 0:
            break
        k = len(pending)
        flat = np.minimum(np.searchsorted(cdf, rng.random(k) * total, side="right"), cdf.size - 1)
        b = bidx[flat // n_lev]
        z = levels[flat % n_lev]
        side = rng.integers(0, 4, k)
        f, g = _facade(city.footprints, b, side, z, m)
        ok = np.array([_goal_ok(occ, gg, m) for gg in g], dtype=bool)
        done = pending[ok]
        fire[done], goal[done], bld[done] = f[ok], g[ok], b[ok]
        pending = pending[~ok]
    else:
        if pending.size:
            raise ConfigError(
                f"fire.standoff_m={cfg.standoff_m!r} is not allowed for city {city.city_type!r}: no free stand-off "
                f"voxel {cfg.standoff_m} m from a facade was found for {pending.size} fires after {MAX_ROUNDS} rounds; "
                "give a smaller stand-off"
            )
    ids = city.buildings["id"].to_numpy()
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
        }
    )
