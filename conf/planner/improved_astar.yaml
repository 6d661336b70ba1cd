# Improved A* (uavfire/planners/improved_astar.py): eq. 16, f = a [C1m + w C1n] + b [C2m + w C2n].
# Distance terms in metres, time terms in seconds (eq. 8-9 speeds). docs/planners.md has the rules.
defaults:
  - improved_astar_schema

name: improved_astar
a: 1.0                      # distance weight (per metre) at the start of the flight
b: 0.0                      # time weight (per second) at the start of the flight
schedule: constant          # constant | linear (a -> a_end, b -> b_end with flight progress)
a_end: 1.0                  # linear schedule: distance weight at the goal
b_end: 0.0                  # linear schedule: time weight at the goal
neighbourhood: reduced      # reduced (heading cone + altitude hold, rest deferred) | full
cone_deg: 135.0             # half-angle of the horizontal heading cone
heuristic_weight: 1.15      # w >= 1 on C1n, C2n; 1 keeps the search optimal; 1.15: 3.5-6x fewer expansions at a 1.3-2.7 % length gap on city fires
restore_penalty_cells: 50.0 # key increment of a deferred full-neighbourhood restore (level cells)
max_expansions: 200000000
