"""Monte Carlo city model (paper section 2.3; docs/model.md "City model").

Public API::

    build_city(cfg, seed) -> City          # generate + voxelise a preset
    voxelise(buildings, cfg) -> VoxelGrid  # any buildings table
    read_buildings(path) / write_buildings(df, path)
    city_from_table(buildings, cfg) -> City
"""

# The names load on first use (lazy_loader, SPEC 1), from the imports in __init__.pyi (which
# type checkers and IDEs read): a config check imports the
# city's config schema alone, without pandas and numba.
import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)
