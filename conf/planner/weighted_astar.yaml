# Weighted A* (uavfire/planners/weighted_astar.py): length cost (eq. 6), heuristic x w.
# Bounded suboptimal: its path is at most w times the optimum. Full neighbourhood.
defaults:
  - weighted_astar_schema

name: weighted_astar
w: 1.15                 # heuristic weight in [1, 100]
max_expansions: 200000000
