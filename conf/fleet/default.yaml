defaults:
  - fleet_schema

# The fleet of each fire and its deconfliction (paper 2.2, 4.2, 4.3).
# Schema: uavfire.fleet.config.FleetConfig; reasoning in docs/fleet.md.
size: 2                       # UAVs per fire (the paper: one suppression + one reconnaissance)
roles: [suppression, reconnaissance]   # priority order; cycled when size > len(roles)
launch_interval_s: 5.0        # stagger of launches from the shared base voxel
launch_times_s: []            # or explicit ready times (s after the fire), one per UAV
d_min_m: 5.0                  # UAV-UAV separation D_min (eq. 12)
method: resolve               # resolve (paper: hover-wait / altitude shift) | sipp
max_rounds: 200               # resolution rounds per UAV, then infeasible
max_shift_layers: 3           # largest altitude shift tried per conflict
max_wait_s: 600.0             # largest total wait (ground hold + hover) per UAV
sipp_max_expansions: 50000000 # SIPP budget per UAV, then timeout
smooth: true                  # cubic B-spline smoothing (eq. 17) of the final trajectories
smooth_spacing_m: 1.0         # sample spacing of smoothed curves
availability: independent     # independent (fresh fleet per fire, the paper) | shared
turnaround_s: 300.0           # shared: ground time between two missions of one UAV
shared_fleet_size: null       # shared: UAVs at the base (null: size)
on_station_s: 600.0           # time at the fire after arrival: station reserved, counts for endurance
reserve_returns: true         # fly home after on_station_s (outbound path reversed), reserved like outbound
inflate: true                 # plan on the grid inflated by d_min_m (eq. 12 clearance by construction)
