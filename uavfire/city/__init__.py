"""Monte Carlo city model (paper section 2.3; docs/model.md "City model").

Public API::

    build_city(cfg, seed) -> City          # generate + voxelise a preset
    voxelise(buildings, cfg) -> VoxelGrid  # any buildings table
    read_buildings(path) / write_buildings(df, path)
    city_from_table(buildings, cfg) -> City
"""

from uavfire.city.config import CityConfig, ClusterConfig, NoFlyBox, ResidentialType
from uavfire.city.layout import BUILDING_TYPES
from uavfire.city.model import City, build_city, city_from_table, scenario_rng, scenario_seed
from uavfire.city.table import COLUMNS, TableError, read_buildings, validate_buildings, write_buildings
from uavfire.city.voxel import voxelise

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
