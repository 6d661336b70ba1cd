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

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from uavfire.city.config import CityConfig
from uavfire.errors import ConfigError, check
from uavfire.fire.config import FireConfig
from uavfire.fleet.config import FleetConfig
from uavfire.motion import MotionConfig
from uavfire.planners import PLANNER_CONFIGS
from uavfire.uav import UAVSpec

#: The ``conf/`` directory of the checkout (the package is installed editable).
CONF_DIR = Path(__file__).resolve().parent.parent / "conf"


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
    #: first Monte Carlo repetition; a run covers seeds ``seed .. seed + reps - 1``
    seed: int = 0
    reps: int = 20
    days: float = 7.0
    #: results directory
    out: str = "results"
    #: a MovingAI map to plan on instead of a city (``.map`` or ``.3dmap``)
    map: Optional[str] = None
    #: its scenario file (defaults to MAP + ``.scen`` / ``.3dscen``)
    scen: Optional[str] = None
    #: missions per repetition on a MovingAI map (the first scenarios, spread evenly)
    missions: int = 20

    def __post_init__(self):
        check(self.seed >= 0, "seed", self.seed, "must be >= 0")
        check(self.reps >= 1, "reps", self.reps, "must be >= 1")
        check(self.days > 0, "days", self.days, "must be > 0")
        check(self.missions >= 1, "missions", self.missions, "must be >= 1")
        check(bool(self.out), "out", self.out, "must name a directory")


def _group_schemas() -> dict[str, dict]:
    """``{group: {schema_name: dataclass}}`` from the modules that own them."""
    return {
        "uav": {"uav_schema": UAVSpec},
        "planner": {f"{name}_schema": cls for name, cls in PLANNER_CONFIGS.items()},
        "city": {"city_schema": CityConfig},
        "fire": {"fire_schema": FireConfig},
        "fleet": {"fleet_schema": FleetConfig},
    }


def register() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="config_schema", node=Config)
    for group, schemas in _group_schemas().items():
        for name, node in schemas.items():
            cs.store(group=group, name=name, node=node)


def resolve(cfg: DictConfig) -> Config:
    """Turn a composed config into dataclass objects, running every range check.

    Raises
    ------
    ConfigError
        Naming the first key whose value is out of range.
    """
    try:
        return OmegaConf.to_object(cfg)
    except ConfigError:
        raise
    except Exception as exc:  # omegaconf wraps errors raised in __post_init__
        cause = exc.__cause__ or exc.__context__
        if isinstance(cause, ConfigError):
            raise cause from None
        raise ConfigError(str(exc)) from None


def compose(overrides: list[str] | None = None, config_name: str = "config") -> DictConfig:
    """Compose ``conf/config.yaml`` with overrides (for tests and library use)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    register()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return hydra_compose(config_name=config_name, overrides=list(overrides or []))
