# @package hydra.launcher
# A running Ray cluster (`ray start --head` on one node, `ray start --address=HEAD:6379` on the
# others, uavfire installed on each): every job of a multirun is one Ray task.
#   uavfire-bench --multirun experiment=paper hydra/launcher=ray_cluster out=/shared/results/paper
# (the same as hydra/launcher=ray +hydra.launcher.ray.init.address=auto, with the settings below).
# Needs the ray extra: pip install 'uavfire[ray]'. The results directory and NUMBA_CACHE_DIR must
# be on a file system every node sees; warm the cache once as for Slurm (conf/hydra/launcher/slurm.yaml).
defaults:
  - ray

ray:
  init:
    address: auto         # connect to the cluster this node belongs to
    runtime_env:
      env_vars:
        NUMBA_CACHE_DIR: ${oc.env:NUMBA_CACHE_DIR,${hydra.runtime.cwd}/.numba_cache}
  remote:
    num_cpus: 1           # one core per job: the planners are single-threaded
    max_calls: 1          # a fresh worker process per job (a large city's grids are freed)
