"""Structured configs (dataclasses) registered in Hydra's ConfigStore.

Each config group in ``conf/`` (``city/``, ``planner/``, ``uav/``, ``fire/``) is
backed by a dataclass schema, so a wrong type or an unknown key fails when Hydra
composes the config. Range checks live in each dataclass's ``__post_init__``,
which runs when :func:`resolve` turns the composed config into objects: every
check runs before any work starts, and every message names the key and value.

A planner, city or fire module owns its config dataclass; this module only
collects and registers them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, ListConfig, OmegaConf

from uavfire.atomic import unique_id
from uavfire.city.config import CityConfig, OSMCityConfig
from uavfire.errors import ConfigError, check, check_int, check_range
from uavfire.fire.config import FireConfig
from uavfire.fleet.config import FleetConfig
from uavfire.motion import MotionConfig
from uavfire.planners import PLANNER_CONFIGS, plugin_config
from uavfire.uav import UAVSpec

#: documented ranges of the top-level keys (README "Config groups"): ``seed`` is an
#: int64 column of every table; a run is at most a year of fires; a MovingAI run at most
#: 100 000 queries
MAX_SEED = 2**63 - 1
MAX_REPS = 10_000
MAX_DAYS = 365.0
MAX_MISSIONS = 100_000

#: The config tree: ``conf/`` of the checkout, shipped in the wheel as the package
#: ``uavfire.conf`` (setup.py maps one onto the other), so it is found from any directory.
CONF_MODULE = "uavfire.conf"
#: Hydra's search path for it (``hydra.main``'s ``config_path``)
CONF_PATH = f"pkg://{CONF_MODULE}"
#: the same tree as a directory, for reading one YAML file
CONF_DIR = Path(str(files(CONF_MODULE)))


@dataclass
class Config:
    """The top-level config (``conf/config.yaml``)."""

    city: Any = MISSING
    planner: Any = MISSING
    uav: UAVSpec = field(default_factory=UAVSpec)
    #: the legal moves (``motion.model``: auto | pitch_limited | grid26, ``reach``, ``vertical``)
    motion: MotionConfig = field(default_factory=MotionConfig)
    fire: Any = MISSING
    #: the fleet and its deconfliction (``conf/fleet/``), once that group exists
    fleet: Any = None
    #: first Monte Carlo repetition; a run covers seeds ``seed .. seed + reps - 1``;
    #: an integer in [0, 2^63 - 1], and so is the last seed
    seed: int = 0
    #: repetitions, in [1, 10 000]
    reps: int = 20
    #: simulated days of fires per run, in (0, 365] (and rate x days <= 10 000 fires)
    days: float = 7.0
    #: results directory
    out: str = "results"
    #: a MovingAI map to plan on instead of a city (``.map`` or ``.3dmap``)
    map: Optional[str] = None
    #: its scenario file (defaults to MAP + ``.scen`` / ``.3dscen``); only with ``map``
    scen: Optional[str] = None
    #: missions per repetition on a MovingAI map (the first scenarios, spread evenly), in [1, 100 000]
    missions: int = 20

    def __post_init__(self):
        if isinstance(self.planner, dict):  # a plug-in (conf/planner/custom.yaml): imported and checked now
            self.planner = plugin_config(self.planner)
        check_int("seed", self.seed, 0, MAX_SEED)
        check_int("reps", self.reps, 1, MAX_REPS)
        check(self.seed + self.reps - 1 <= MAX_SEED, "reps", self.reps,
              f"the last seed, seed + reps - 1, must be <= {MAX_SEED} (seed={self.seed})")
        check_range("days", self.days, 0.0, MAX_DAYS, lo_open=True)
        check_int("missions", self.missions, 1, MAX_MISSIONS)
        check(isinstance(self.out, str) and bool(self.out.strip()), "out", self.out, "must name a directory")
        if self.map is None:
            check(self.scen is None, "scen", self.scen,
                  "applies to a MovingAI map only: give map=PATH with it, or drop scen= on a city run")
        else:
            check(bool(str(self.map).strip()), "map", self.map, "must name a MovingAI .map or .3dmap file")
        # across groups: the work a run would do, refused before any of it starts
        if isinstance(self.fleet, FleetConfig) and isinstance(self.uav, UAVSpec):
            self.fleet.check_flight(self.uav)
        if self.map is None and isinstance(self.city, CityConfig) and isinstance(self.fire, FireConfig):
            self.fire.check_period(self.city.name, self.days)
        if isinstance(self.motion, MotionConfig) and isinstance(self.uav, UAVSpec):
            # the move set the run will fly (refuses a pitch / reach pair beyond the move cap)
            moves = self.motion.move_set(self.uav.max_pitch_deg, on_city=self.map is None)
            check_motion = getattr(self.planner, "check_motion", None)  # a planner defined for one move set (jps)
            if callable(check_motion):
                check_motion(moves.name)


def _group_schemas() -> dict[str, dict]:
    """``{group: {schema_name: dataclass}}`` from the modules that own them."""
    return {
        "uav": {"uav_schema": UAVSpec},
        "planner": {f"{name}_schema": cls for name, cls in PLANNER_CONFIGS.items()},
        "city": {"city_schema": CityConfig, "osm_schema": OSMCityConfig},
        "fire": {"fire_schema": FireConfig},
        "fleet": {"fleet_schema": FleetConfig},
    }


def register() -> None:
    """Store the schemas in Hydra's ConfigStore and our resolvers in OmegaConf (idempotent).

    ``${uavfire.unique:}`` is :func:`~uavfire.atomic.unique_id` (host, pid, random), once per
    config (cached, and copied into every job's config by Hydra): the sweep directory's suffix,
    so two sweeps that start in the same second on any hosts never share a folder.
    """
    if not OmegaConf.has_resolver("uavfire.unique"):
        OmegaConf.register_new_resolver("uavfire.unique", unique_id, use_cache=True)
    cs = ConfigStore.instance()
    # a schema already stored is not converted again (about 5 ms each): ``python -m uavfire.bench``
    # runs bench.py twice, as __main__ and as the module of its Hydra callback (the cold start)
    if not _stored(cs, None, "config_schema", Config):
        cs.store(name="config_schema", node=Config)
    for group, schemas in _group_schemas().items():
        for name, node in schemas.items():
            if not _stored(cs, group, name, node):
                cs.store(group=group, name=name, node=node)


def _stored(cs: ConfigStore, group: str | None, name: str, schema) -> bool:
    """Whether ``cs`` holds ``group/name`` as a structured config of ``schema``."""
    cur = cs.repo if group is None else cs.repo.get(group)
    node = cur.get(f"{name}.yaml") if isinstance(cur, dict) else None
    return node is not None and OmegaConf.get_type(node.node) is schema


def resolve(cfg: DictConfig) -> Config:
    """Turn a composed config into dataclass objects, running every range check.

    Raises
    ------
    ConfigError
        Naming the first key whose value is out of range.
    """
    check_known_keys(cfg)
    try:
        return OmegaConf.to_object(cfg)
    except ConfigError:
        raise
    except Exception as exc:  # omegaconf wraps errors raised in __post_init__
        cause = exc.__cause__ or exc.__context__
        if isinstance(cause, ConfigError):
            raise cause from None
        raise ConfigError(str(exc)) from None


def check_known_keys(node, prefix: str = "") -> None:
    """Refuse a key that no schema declares (a ``+key=value`` addition, say).

    Hydra's ``+`` adds keys to a structured config, and :func:`resolve` would drop
    them silently while they still changed the run id (the hash of the composed
    config). Keys under a ``Dict[str, ...]`` field (``fire.rate_per_day.metro``)
    are data, not schema keys, and are allowed.
    """
    if isinstance(node, (DictConfig, ListConfig)) and (node._is_none() or node._is_missing()):
        return
    if isinstance(node, ListConfig):
        for i, v in enumerate(node):
            check_known_keys(v, f"{prefix}[{i}]")
        return
    if not isinstance(node, DictConfig):
        return
    schema = OmegaConf.get_type(node)
    fields = {f.name for f in dataclasses.fields(schema)} if dataclasses.is_dataclass(schema) else None
    for key in node.keys():
        if prefix == "" and key == "hydra":
            continue
        name = f"{prefix}.{key}" if prefix else str(key)
        if fields is not None and key not in fields:
            raise ConfigError(
                f"+{name}={OmegaConf.select(node, str(key), throw_on_missing=False)!r} is not allowed: "
                f"{schema.__name__} has no key {key!r}; allowed keys: {', '.join(sorted(fields))}"
            )
        check_known_keys(node._get_node(key), name)


def compose(overrides: list[str] | None = None, config_name: str = "config") -> DictConfig:
    """Compose ``conf/config.yaml`` with overrides (for tests and library use)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module

    register()
    with initialize_config_module(config_module=CONF_MODULE, version_base="1.3"):
        return hydra_compose(config_name=config_name, overrides=list(overrides or []))
