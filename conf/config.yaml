# uavfire: one experiment = one (city, planner) over seeds seed .. seed+reps-1.
# Schema: uavfire.config.Config (unknown keys and wrong types fail at start).
defaults:
  - config_schema
  - city: small
  - planner: astar
  - uav: m300
  - fire: default
  - override hydra/job_logging: stdout
  - _self_

seed: 0
reps: 20
days: 7.0
out: results
map: null
scen: null
missions: 20

# A single run writes nothing but its results: no Hydra output directory, logs to
# stdout (so bad input leaves no files behind). A multirun keeps Hydra's per-job
# config snapshots inside the results directory.
hydra:
  output_subdir: null
  run:
    dir: .
  sweep:
    dir: ${out}/_hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
