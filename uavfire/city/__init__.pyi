"""The names of :mod:`uavfire.city`, for type checkers and IDEs; at run time ``__init__.py``
loads each on first use from the module named here (lazy_loader.attach_stub)."""

from .config import CityConfig, ClusterConfig, NoFlyBox, ResidentialType
from .layout import BUILDING_TYPES
from .model import City, build_city, city_from_table, scenario_rng, scenario_seed
from .table import COLUMNS, TableError, read_buildings, validate_buildings, write_buildings
from .voxel import voxelise

__all__ = [
    "BUILDING_TYPES",
    "COLUMNS",
    "City",
    "CityConfig",
    "ClusterConfig",
    "NoFlyBox",
    "ResidentialType",
    "TableError",
    "build_city",
    "city_from_table",
    "read_buildings",
    "scenario_rng",
    "scenario_seed",
    "validate_buildings",
    "voxelise",
    "write_buildings",
]
