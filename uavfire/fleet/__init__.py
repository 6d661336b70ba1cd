"""The fleet of one fire: reservations, deconfliction, SIPP, separation check.

Public API::

    plan_fleet(grid, base_voxel, goal_voxel, uav, fleet_cfg, planner, t0_s, reservations) -> FleetResult
    check_separation(trajectories, d_min_m, grid=None, dt_s=0.1) -> list[SeparationViolation]
    Reservations(grid, radius_m), required_radius_m(d_min_m, cell_m, max_segment_m)

See docs/fleet.md for the rules and every decision behind them.
"""

# The names load on first use (lazy_loader, SPEC 1), from the imports in __init__.pyi (which
# type checkers and IDEs read): a config check imports the fleet's config schema alone, and a
# resolve-after run never SIPP's kernels.
import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach_stub(__name__, __file__)
