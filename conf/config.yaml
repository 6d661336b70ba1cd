# uavfire: one experiment = one (city, planner) over seeds seed .. seed+reps-1.
# Schema: uavfire.config.Config (unknown keys and wrong types fail at start).
defaults:
  - config_schema
  - city: small
  - planner: astar
  - uav: m300
  - fire: default
  - fleet: default
  - _self_
  # named, versioned sweeps: experiment=paper | weights | smoke (conf/experiment/)
  - experiment: null
  - override hydra/job_logging: stdout

seed: 0
reps: 20
days: 7.0
out: results
map: null
scen: null
missions: 20

# A run writes nothing but its results: no Hydra output directory, logs to stdout
# (so bad input leaves no files behind). A multirun's sweep directory, inside the
# results directory, holds only the records of failed jobs (_failures/).
hydra:
  output_subdir: null
  run:
    dir: .
  sweep:
    dir: ${out}/_hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    sweep_report:
      _target_: uavfire.bench.SweepReport
