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
  # logging: INFO to stdout, warnings and errors to stderr (uavfire/log.py); =quiet for warnings only
  - override hydra/job_logging: uavfire
  - override hydra/hydra_logging: uavfire

seed: 0
reps: 20
days: 7.0
out: results
map: null
scen: null
missions: 20

# A run writes nothing but its results: no Hydra output directory, logs to stdout / stderr
# (so bad input leaves no files behind). A multirun's sweep directory, inside the
# results directory, holds only the records of failed jobs (_failures/) and of its
# progress (_progress/: each job that ended, for the n/N and ETA lines).
hydra:
  output_subdir: null
  run:
    dir: .
  sweep:
    # the time, then host-pid-random (${uavfire.unique:}): two sweeps started together never share it
    dir: ${out}/_hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}_${uavfire.unique:}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    sweep_report:
      _target_: uavfire.bench.SweepReport
