# uavfire: one experiment = one (city, planner) over seeds seed .. seed+reps-1.
# Schema: uavfire.config.Config (unknown keys and wrong types fail at start).
defaults:
  - config_schema
  - city: small
  - planner: astar
  - uav: m300
  - fire: default
  - _self_

seed: 0
reps: 20
days: 7.0
out: results
map: null
scen: null
missions: 20
