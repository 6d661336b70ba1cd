"""The Python API: one call per job, for notebooks and scripts.

Every call takes the same config the command line composes (``conf/``, checked
by the same schemas), so a notebook and ``uavfire-bench`` build the same city,
the same fires and the same problems::

    from uavfire import build_city, sample_fires, fire_problem, plan, plan_fleet, load_results

    city = build_city("small", seed=0)                   # the Monte Carlo city of (type, seed)
    fires = sample_fires(city, days=1.0)                 # its Poisson fire stream
    problem = fire_problem(city, fires.iloc[0])          # base -> stand-off voxel of one fire
    a = plan(problem, "astar")                           # one UAV, one planner -> PlanResult
    b = plan(problem, "rrt_star", time_budget_s=0.5)     # same order for every planner
    fleet = plan_fleet(problem, "improved_astar")        # the fire's fleet, deconflicted -> FleetResult
    missions = load_results("results/smoke")             # a results directory's missions table

A planner argument is always the second one, and is a planner name (``astar``,
``improved_astar``, ``weighted_astar``, ``rrt_star``, ``apf``), a plug-in's dotted
class path (``mypkg.MyPlanner``, docs/planners.md "Your own planner"), a planner
config dataclass, or a planner object; keyword arguments are its parameters.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from uavfire.config import Config, compose, resolve
from uavfire.errors import ConfigError, check
from uavfire.problem import PlanResult, Problem

__all__ = ["build_city", "config", "draw", "fire_problem", "load_results", "make_planner", "plan", "plan_fleet",
           "sample_fires"]


def config(*overrides: str) -> Config:
    """The resolved config of ``uavfire-bench OVERRIDES...`` (same defaults, same checks).

    Examples
    --------
    >>> config("city=dual", "fleet.size=3").fleet.size
    3

    Raises
    ------
    ConfigError
        A value out of range, naming the key (as the command line exits 2).
    """
    try:
        return resolve(compose(list(overrides)))
    except ConfigError:
        raise
    except Exception as exc:  # Hydra's composition errors: an unknown group option or key
        raise ConfigError(f"{' '.join(overrides)}: {exc}") from None


def _replace(cfg, changes: dict, what: str):
    """``cfg`` with ``changes`` applied; the dataclass's own checks run again."""
    if not changes:
        return cfg
    names = {f.name for f in dataclasses.fields(cfg)}
    unknown = sorted(set(changes) - names)
    check(not unknown, what, unknown, f"unknown keys; allowed: {', '.join(sorted(names))}")
    return dataclasses.replace(cfg, **changes)


def build_city(city="small", seed: int = 0, **changes):
    """The Monte Carlo city of (city type, seed), voxelised (paper section 2.3).

    Parameters
    ----------
    city : str or CityConfig
        A preset of ``conf/city/`` (``small``, ``dual``, ``large``, ``osm``) or a config.
    seed : int
        Scenario seed: the city depends only on (city type, seed).
    **changes
        City config keys to change (``cell_m=10.0``), checked like ``city.cell_m=10``.

    Returns
    -------
    uavfire.city.City
    """
    from uavfire.city import CityConfig
    from uavfire.city import build_city as _build

    cfg = city if isinstance(city, CityConfig) else config(f"city={city}").city
    return _build(_replace(cfg, changes, "city"), int(seed))


def sample_fires(city, seed: int | None = None, days: float = 7.0, fire="default", **changes) -> pd.DataFrame:
    """The fire events of ``days`` simulated days on ``city`` (eq. 3-5, a Poisson stream).

    Parameters
    ----------
    city : uavfire.city.City
    seed : int, optional
        Scenario seed; default the city's own (fires depend only on (city type, seed)).
    days : float
    fire : str or FireConfig
        A preset of ``conf/fire/`` or a config; ``**changes`` change its keys.

    Returns
    -------
    DataFrame
        One row per fire, by time (docs/model.md "Fire model"): ``fire_id``,
        ``time_s``, the building and the stand-off goal voxel ``goal_x, goal_y, goal_z``.
    """
    from uavfire.fire import FireConfig
    from uavfire.fire import sample_fires as _sample

    cfg = fire if isinstance(fire, FireConfig) else config(f"fire={fire}").fire
    seed = city.seed if seed is None else seed
    check(seed is not None, "seed", seed, "give the scenario seed (this city was read from a table)")
    return _sample(city, _replace(cfg, changes, "fire"), int(seed), float(days))


#: the last airspace built (inflating a city's grid takes a while; a notebook plans many fires on one city)
_AIRSPACE: dict = {}


def _airspace(city, cfg: Config):
    from uavfire.experiment import Scenario, airspace

    key = (id(city), id(city.grid), repr(cfg.fleet), repr(cfg.uav), repr(cfg.motion))
    if key not in _AIRSPACE:
        sc = Scenario(city.city_type, city.grid, [], city.buildings, base=tuple(city.base_voxel),
                      band_m=tuple(city.band_m), band_z=tuple(city.band_z))
        _AIRSPACE.clear()
        _AIRSPACE[key] = (city, airspace(cfg, sc))  # the city is held so its id is not reused
    return _AIRSPACE[key][1]


def fire_problem(city, fire, *overrides: str, t0_s: float | None = None) -> Problem:
    """The problem of one fire as the benchmark poses it: from the base to the fire's stand-off voxel.

    The grid is the planning grid of a run (inflated by the fleet's D_min, eq. 12,
    the take-off shaft kept), the moves are pitch-limited (eq. 13) and vertical
    climbs end at the band's lower edge (eq. 11).

    Parameters
    ----------
    city : uavfire.city.City
    fire : row of :func:`sample_fires`, or a goal voxel ``(x, y, z)``
    *overrides : str
        Config overrides for the UAV, fleet and motion model (``"uav.max_pitch_deg=25"``).
    t0_s : float, optional
        Launch time; default the fire's ``time_s`` (0 for a bare goal voxel).
    """
    cfg = config(f"city={city.city_type}" if city.city_type in ("small", "dual", "large") else "city=small",
                 *overrides)
    air = _airspace(city, cfg)
    if isinstance(fire, (tuple, list, np.ndarray)):
        goal, time_s = tuple(int(c) for c in fire), 0.0
    else:
        get = fire.get if hasattr(fire, "get") else lambda k, d=None: getattr(fire, k, d)
        goal, time_s = (int(get("goal_x")), int(get("goal_y")), int(get("goal_z"))), float(get("time_s", 0.0))
    return Problem(air.plan_grid, air.base, goal, air.uav, reservations=None,
                   t0_s=float(time_s if t0_s is None else t0_s), motion=air.motion, takeoff_top_z=air.takeoff_top_z)


def make_planner(planner="astar", **params):
    """A planner object from a name, a plug-in class path, a config dataclass or a planner.

    Raises
    ------
    ConfigError
        An unknown name, a class path that cannot be imported or does not
        implement ``plan(Problem) -> PlanResult``, or a bad parameter.
    """
    from uavfire import planners

    if isinstance(planner, str):
        return planners.make_planner(planners.planner_config(planner, params))
    if dataclasses.is_dataclass(planner) and not isinstance(planner, type):
        return planners.make_planner(_replace(planner, params, "planner"))
    check(not params, "params", params, "apply to a planner given by name or config, not to a planner object")
    planners.check_interface(planner, "planner", planner)
    return planner


def plan(problem: Problem, planner="astar", **params) -> PlanResult:
    """Plan one UAV's flight: ``planner`` on ``problem`` (docs/planners.md).

    Parameters
    ----------
    problem : Problem
        From :func:`fire_problem`, or built by hand on any grid.
    planner : str, config or planner object
        Which planner (:func:`make_planner`); ``**params`` its parameters.

    Returns
    -------
    PlanResult
        Never raises for a planning failure: ``status`` and ``message`` say what happened.
    """
    return make_planner(planner, **params).plan(problem)


def plan_fleet(problem: Problem, planner="astar", fleet=None, **params):
    """Plan the fleet of one fire: goals, deconfliction, smoothing and checks (paper 4.2-4.3).

    Parameters
    ----------
    problem : Problem
        The lead UAV's problem (:func:`fire_problem`): its grid, start (the base),
        goal, UAV, launch time, motion model and reservations serve the whole fleet.
    planner : str, config or planner object
        As for :func:`plan`; ``**params`` its parameters.
    fleet : FleetConfig or sequence of str, optional
        The fleet (``conf/fleet/default.yaml``), or overrides of it (``["fleet.size=3"]``).

    Returns
    -------
    uavfire.fleet.FleetResult
    """
    from uavfire.fleet import FleetConfig
    from uavfire.fleet import plan_fleet as _plan_fleet

    if not isinstance(fleet, FleetConfig):
        fleet = config(*(fleet or ())).fleet
    return _plan_fleet(problem.grid, problem.start, problem.goal, problem.uav, fleet, make_planner(planner, **params),
                       t0_s=problem.t0_s, reservations=problem.reservations, motion=problem.motion,
                       takeoff_top_z=problem.takeoff_top_z)


def load_results(out, table: str = "missions") -> pd.DataFrame:
    """One table of a results directory, every intact run (docs/results.md).

    ``table`` is ``missions``, ``legs``, ``trajectories`` or ``cities``; ``city`` and
    ``planner`` are columns. Damaged runs are left out (``uavfire-check`` names them).
    """
    from uavfire.results import ResultStore

    check(Path(out).is_dir(), "out", str(out), "must be a results directory written by uavfire-bench")
    return ResultStore(out).load(table)


def draw(city, plans: Mapping[str, object], path=None, ax=None, margin_m: float | None = None):
    """A top view of ``city`` (roofs by height) with each plan's flight over it.

    Parameters
    ----------
    city : uavfire.city.City
    plans : mapping of label -> PlanResult or FleetResult
        A FleetResult draws each UAV's leg.
    path : str or Path, optional
        Save the figure there (format from the extension) and close it.
    ax : matplotlib Axes, optional
    margin_m : float, optional
        Show only the flights' bounding box grown by this margin (default: the whole city).

    Returns
    -------
    matplotlib Axes, or the saved path
    """
    import matplotlib.pyplot as plt

    from uavfire.atomic import save_figure

    fig, ax = plt.subplots(figsize=(7, 7)) if ax is None else (ax.figure, ax)
    ny, nx = city.top_z.shape
    c = city.cfg.cell_m
    roofs = np.ma.masked_equal(city.top_z * c, 0)
    im = ax.imshow(roofs, origin="lower", extent=(0, nx * c, 0, ny * c), cmap="Greys", interpolation="nearest")
    fig.colorbar(im, ax=ax, shrink=0.7, label="roof height (m)")
    drawn = [city.base_m[None, :2]]
    styles = ["-", "--", "-.", ":"]
    colours = plt.get_cmap("tab10").colors
    for i, (label, res) in enumerate(plans.items()):
        legs = [(label, res.path)] if isinstance(res, PlanResult) else [
            (f"{label} uav {lg.uav}", lg.path) for lg in res.legs if lg.ok]
        for j, (name, p) in enumerate(legs):
            if len(p) == 0:
                continue
            w = city.grid.voxel_to_world(p)
            drawn.append(w[:, :2])
            ax.plot(w[:, 0], w[:, 1], styles[i % len(styles)], color=colours[(i + j) % len(colours)], lw=1.6,
                    label=name)
    ax.plot(*city.base_m[:2], marker="^", color="black", ms=9, ls="none", label="base")
    ax.set(xlabel="x, east (m)", ylabel="y, north (m)", aspect="equal")
    if margin_m is not None:
        xy = np.vstack(drawn)
        lo, hi = xy.min(axis=0) - margin_m, xy.max(axis=0) + margin_m
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]))
    ax.legend(loc="upper right", fontsize=8)
    if path is None:
        return ax
    return save_figure(fig, path, dpi=150)
