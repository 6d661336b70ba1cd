# Improved A* (uavfire/planners/improved_astar.py), eq. 16 as the paper writes it:
#   f = a [C1m + C1n] + b [C2m + C2n]
# C1 distance (m), C2 time (s, eq. 8-9 speeds) measured against the fleet's last arrival
# (eq. 10), a falling and b rising in proportion to flight progress, and a reduced
# neighbourhood (heading toward the goal, altitude hold; the rest deferred, never dropped).
# docs/planners.md justifies the defaults; weighted_astar is the heuristic-weight variant.
defaults:
  - improved_astar_schema

name: improved_astar
a: 1.0                      # distance weight (per metre) at take-off
b: 0.0                      # time weight (per second) at take-off
schedule: linear            # constant | linear (a -> a_end, b -> b_end with flight progress)
a_end: 0.5                  # distance weight at the goal: the weight passes from distance ...
b_end: 11.5                 # ... to time; 11.5 = 0.5 x 23 m/s cruise keeps a level move at its length, so only slow climbs get dearer late
neighbourhood: reduced      # reduced (heading cone + altitude hold, rest deferred) | full
cone_deg: 135.0             # half-angle of the horizontal heading cone
heuristic_weight: 1.0       # w on C1n, C2n: 1 as in eq. 16 (weighted_astar is the w > 1 planner)
heuristic_weights: current  # C1n, C2n weighted with the a, b in force at the voxel, as eq. 16 is written | smallest (admissible, many more expansions)
restore_penalty_cells: 50.0 # key increment of a deferred full-neighbourhood restore (level cells)
fleet_coupled: true         # C2 against the fleet's last arrival (eq. 10): "the last drone" of eq. 16
max_expansions: 200000000
