# Exact A* (uavfire/planners/astar.py): minimum path length, the optimality reference.
defaults:
  - astar_schema

name: astar
max_expansions: 200000000
