"""Planners: one module per planner, each a planner class and its kernels; the config
dataclasses in :mod:`uavfire.planners.configs` (each module re-exports its own).

:data:`PLANNERS` maps a ``planner.name`` to its class; :data:`PLANNER_CONFIGS` to
its config schema (registered in Hydra's ConfigStore by :mod:`uavfire.config`).

A planner outside the package (a *plug-in*, docs/planners.md "Your own planner")
is any class whose instances have a ``name`` and a ``plan(problem) -> PlanResult``
method (:class:`Planner`). It is named by config alone, either by
its class path (``planner=custom planner._target_=mypkg.MyPlanner``) or by an
entry point of the group :data:`ENTRY_POINT_GROUP` (``planner=custom
planner.name=mine``); the planner node's other keys are its constructor's keyword
arguments. :func:`plugin_config` loads and checks it before any work starts.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from uavfire.errors import ConfigError, check
from uavfire.planners.configs import (APFConfig, AStarConfig, ImprovedAStarConfig, JPSConfig, RRTStarConfig,
                                      WeightedAStarConfig)
from uavfire.problem import PlanResult, Problem

if TYPE_CHECKING:
    from uavfire.planners.apf import APF
    from uavfire.planners.astar import AStar
    from uavfire.planners.improved_astar import ImprovedAStar
    from uavfire.planners.jps import JPS
    from uavfire.planners.rrt_star import RRTStar
    from uavfire.planners.weighted_astar import WeightedAStar

#: planner name -> (module, class): each module holds its planner's numba kernels, and a run
#: imports only the one it plans with (the others' dispatchers cost 0.1-0.2 s to build at
#: import, the cold start to the first plan: docs/benchmarks.md)
_CLASSES = {"astar": ("uavfire.planners.astar", "AStar"),
            "improved_astar": ("uavfire.planners.improved_astar", "ImprovedAStar"),
            "weighted_astar": ("uavfire.planners.weighted_astar", "WeightedAStar"),
            "rrt_star": ("uavfire.planners.rrt_star", "RRTStar"),
            "apf": ("uavfire.planners.apf", "APF"),
            "jps": ("uavfire.planners.jps", "JPS")}


class _Planners(Mapping):
    """``{planner name: class}``, each class imported on first lookup (its module and kernels)."""

    def __getitem__(self, name: str) -> type:
        mod, cls = _CLASSES[name]
        return getattr(importlib.import_module(mod), cls)

    def __contains__(self, name) -> bool:
        return name in _CLASSES

    def __iter__(self) -> Iterator[str]:
        return iter(_CLASSES)

    def __len__(self) -> int:
        return len(_CLASSES)

    def __repr__(self) -> str:
        return f"PLANNERS({', '.join(_CLASSES)})"


PLANNERS: Mapping[str, type] = _Planners()
PLANNER_CONFIGS = {"astar": AStarConfig, "improved_astar": ImprovedAStarConfig, "weighted_astar": WeightedAStarConfig,
                   "rrt_star": RRTStarConfig, "apf": APFConfig, "jps": JPSConfig}


def __getattr__(name: str):
    """The planner classes (``from uavfire.planners import AStar``), imported on first use (PEP 562)."""
    for mod, cls in _CLASSES.values():
        if cls == name:
            value = getattr(importlib.import_module(mod), cls)
            globals()[name] = value  # later lookups skip this function
            return value
    raise AttributeError(f"module 'uavfire.planners' has no attribute {name!r}")

@runtime_checkable
class Planner(Protocol):
    """What every planner provides, uavfire's and a plug-in's (:func:`check_interface` checks it).

    ``name`` labels its rows (the ``planner`` column and partition); ``plan`` receives
    the problem, never mutates its grid, and returns a :class:`~uavfire.problem.PlanResult`
    whose ``status`` says how it ended (a failure is a status and a message, not an exception).
    """

    name: str

    def plan(self, problem: Problem) -> PlanResult:  # pragma: no cover - protocol
        ...


#: the entry point group a package registers its planners in (``name = "mypkg.module:MyPlanner"``)
ENTRY_POINT_GROUP = "uavfire.planners"
#: a plug-in's name is a results partition (``planner=<name>/``) and a report label
NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_.-]{0,63}$")


@dataclass
class PluginConfig:
    """A planner outside uavfire: its class, its name in the results, its keyword arguments.

    Built from the planner node of a run's config by :func:`plugin_config`, which
    imports the class and builds one planner, so every failure is reported at start.
    """

    #: ``package.module.Class`` or ``package.module:Class``
    target: str
    #: the ``planner`` partition and label of its rows (default: the class's ``name``)
    name: str
    #: keyword arguments of the class
    params: dict = field(default_factory=dict)
    #: the class itself (not part of the config)
    cls: Any = field(default=None, repr=False, compare=False)


def _entry_point(name: str):
    return next((ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name), None)


def load_class(target: str, key: str = "planner._target_"):
    """The class a ``_target_`` names (``pkg.mod.Class`` or ``pkg.mod:Class``); ConfigError naming it if it cannot be imported."""
    check(isinstance(target, str) and bool(target.strip()), key, target, "must name a class: package.module.Class")
    mod_name, sep, attr = target.partition(":") if ":" in target else target.rpartition(".")
    if not sep or not mod_name or not attr:
        raise ConfigError(f"{key}={target!r} is not allowed: name a class as package.module.Class")
    try:
        module = importlib.import_module(mod_name)
    except Exception as exc:  # noqa: BLE001 - any import failure of user code is bad input
        raise ConfigError(f"{key}={target!r} cannot be imported: module {mod_name!r}: "
                          f"{type(exc).__name__}: {exc}") from None
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"{key}={target!r} cannot be imported: module {mod_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return obj


def check_interface(obj, key: str, value) -> None:
    """Refuse a planner (class or instance) without ``plan(problem)`` and a string ``name``.

    Raises
    ------
    ConfigError
        Naming ``key``, ``value`` and the part of the interface that is missing.
    """
    head = f"{key}={value!r} does not implement the planner interface (name: str, plan(problem) -> PlanResult)"
    plan = getattr(obj, "plan", None)
    if not callable(plan):
        raise ConfigError(f"{head}: it has no method plan")
    try:
        sig = inspect.signature(plan)
    except (TypeError, ValueError):
        return
    params = [p for p in sig.parameters.values() if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if isinstance(obj, type) and params and params[0].name in ("self", "cls"):
        params = params[1:]
    required = [p for p in params if p.default is p.empty]
    varargs = any(p.kind is p.VAR_POSITIONAL for p in sig.parameters.values())
    if not (len(required) <= 1 and (len(params) >= 1 or varargs)):
        raise ConfigError(f"{head}: plan{sig} must take exactly one argument, the Problem")
    if not isinstance(obj, type) and not isinstance(getattr(obj, "name", None), str):
        raise ConfigError(f"{head}: its name is {getattr(obj, 'name', None)!r}, not a string")


def plugin_config(node: dict) -> PluginConfig:
    """Load and check the plug-in planner a config's ``planner`` node names.

    ``node`` holds ``_target_`` (a class path) or ``name`` (an entry point of
    :data:`ENTRY_POINT_GROUP`), and the class's keyword arguments. The class is
    imported, checked and instantiated once, so a bad path, a class that is not a
    planner or a bad parameter fails here, naming it.
    """
    node = dict(node)
    target, name = node.pop("_target_", None), node.pop("name", None)
    if target is None:
        check(name is not None, "planner._target_", target,
              f"give planner._target_=package.module.Class, or planner.name= an entry point of group "
              f"{ENTRY_POINT_GROUP!r}")
        ep = _entry_point(str(name))
        if ep is None:
            known = sorted({e.name for e in entry_points(group=ENTRY_POINT_GROUP)})
            raise ConfigError(f"planner.name={name!r} is neither a uavfire planner ({', '.join(sorted(PLANNERS))}) "
                              f"nor an entry point of group {ENTRY_POINT_GROUP!r} (installed: {', '.join(known) or 'none'})")
        target = ep.value
        try:
            cls = ep.load()
        except Exception as exc:  # noqa: BLE001
            raise ConfigError(f"planner.name={name!r}: entry point {ep.value!r} cannot be imported: "
                              f"{type(exc).__name__}: {exc}") from None
        key = f"entry point {name!r} ({ENTRY_POINT_GROUP})"
    else:
        cls = load_class(target)
        key = "planner._target_"
    check(isinstance(cls, type), key, target, "must name a class (its instances plan)")
    check_interface(cls, key, target)
    try:
        planner = cls(**node)
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 - the class's own checks of its parameters
        raise ConfigError(f"planner {target} with parameters {node}: {type(exc).__name__}: {exc}") from None
    check_interface(planner, key, target)
    name = str(name if name is not None else planner.name)
    check(bool(NAME_RE.match(name)), "planner.name", name,
          "must start with a letter and hold only letters, digits, '_', '.', '-' (it names a results directory)")
    check(name not in PLANNERS or cls is PLANNERS[name], "planner.name", name,
          f"is a uavfire planner's name; give the plug-in a name of its own (planner.name=...)")
    return PluginConfig(target=str(target), name=name, params=node, cls=cls)


class PluginPlanner:
    """A plug-in planner as the experiment runs it: its config's name, its result type checked."""

    def __init__(self, cfg: PluginConfig):
        self.cfg = cfg
        self.name = cfg.name
        self.inner = cfg.cls(**cfg.params)

    def plan(self, problem) -> PlanResult:
        res = self.inner.plan(problem)
        if not isinstance(res, PlanResult):  # a bug of the plug-in: the mission row says so
            raise TypeError(f"{self.cfg.target}.plan returned {type(res).__name__}, not a uavfire.problem.PlanResult")
        return res


def planner_config(name: str, params: dict | None = None):
    """The config of planner ``name`` (a uavfire planner, an entry point or a class path) with ``params``."""
    params = dict(params or {})
    if name in PLANNER_CONFIGS:
        return PLANNER_CONFIGS[name](**params)
    if _entry_point(name) is not None:
        return plugin_config({"name": name, **params})
    if "." in name or ":" in name:
        return plugin_config({"_target_": name, **params})
    raise ConfigError(f"planner={name!r} is not allowed: allowed {', '.join(sorted(PLANNERS))}, an entry point of "
                      f"group {ENTRY_POINT_GROUP!r}, or a class path package.module.Class")


def make_planner(cfg):
    """Build the planner a resolved planner config names."""
    if isinstance(cfg, PluginConfig):
        return PluginPlanner(cfg)
    check(cfg.name in PLANNERS, "planner.name", cfg.name, f"allowed: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[cfg.name].from_config(cfg)
