# APF (uavfire/planners/apf.py): steepest descent on attraction + repulsion (distance field),
# local minima escaped by basin filling (raised voxels = virtual obstacles).
defaults:
  - apf_schema

name: apf
attract_gain: 1.0       # potential per metre of distance to the goal
repulse_gain: 500.0     # k_rep of 0.5 k_rep (1/rho - 1/rho0)^2
influence_m: 10.0       # rho0: repulsion acts closer than this to an obstacle
raise_cells: 1.0        # raise of a local minimum above its lowest neighbour (cells of attraction)
max_iterations: 1000000 # step budget
max_escapes: 200000     # local-minimum escape budget
time_budget_s: 0.2      # wall clock per leg, read between kernel chunks: the anytime planners' shared default
