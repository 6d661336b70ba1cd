# RRT* (uavfire/planners/rrt_star.py): continuous tree, voxel-traversal segment checks,
# bucket-grid neighbour queries, Karaman & Frazzoli rewiring radius. Cost = length (eq. 6).
defaults:
  - rrt_star_schema

name: rrt_star
max_iterations: 20000   # samples drawn
time_budget_s: 2.0      # wall clock, checked between kernel chunks
step_cells: 6.0         # steering step eta (cells); also bucket edge and radius cap
goal_bias: 0.05         # probability of sampling the goal
gamma_factor: 1.1       # gamma = gamma_factor * gamma* (Karaman & Frazzoli 2011)
seed: 0                 # mixed with start and goal: deterministic per problem
