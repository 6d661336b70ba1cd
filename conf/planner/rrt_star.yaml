# RRT* (uavfire/planners/rrt_star.py): first solution by cost-bounded RRT-Connect, then
# RRT* refinement; continuous tree, voxel-traversal segment checks,
# bucket-grid neighbour queries, Karaman & Frazzoli rewiring radius, informed sampling in the
# altitude band, yaw-limited edges, legal shortcuts. Cost = length (eq. 6).
defaults:
  - rrt_star_schema

name: rrt_star
max_iterations: 1000000 # iteration cap; set it low (with a large time_budget_s) for deterministic runs
time_budget_s: 0.2      # wall clock per leg, read between kernel chunks: the anytime planners' shared default
converge_window: 10000  # early stop: best cost fell by <= converge_rtol over this many iterations (0: never)
converge_rtol: 0.001
informed: true          # sample the informed set (prolate hyperspheroid) once a solution exists
connect: true           # first solution by RRT-Connect (start and goal trees), then RRT* refinement
step_cells: 12.0        # steering step eta (cells); also bucket edge and radius cap
goal_bias: 0.05         # probability of sampling the goal
gamma_factor: 1.1       # gamma = gamma_factor * gamma* (Karaman & Frazzoli 2011)
seed: 0                 # mixed with start and goal: deterministic per problem
