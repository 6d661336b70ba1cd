# @package _global_
# Improved A* over a grid of eq. 16 weights (a: distance, b: time), against
# exact A* on the same fires (the report pairs them).
#   python -m uavfire.bench --multirun experiment=weights
days: 7.0
reps: 1
planner: improved_astar
hydra:
  sweeper:
    params:
      city: small,dual,large
      planner.a: 1.0,0.75,0.5,0.25
      planner.b: 0.0,0.25,0.5,0.75
      seed: range(0,5)
