# @package hydra.launcher
# A Slurm cluster through submitit: every job of a multirun is one task of a Slurm job array.
#   uavfire-bench --multirun experiment=paper hydra/launcher=slurm hydra.launcher.partition=NAME out=/shared/results/paper
# The results directory and NUMBA_CACHE_DIR must be on a file system every node sees.
# Warm the shared numba cache once before the first sweep (a few minutes on one core), so
# that the array tasks load compiled kernels instead of compiling them all at once:
#   NUMBA_CACHE_DIR=/shared/uavfire-numba uavfire-bench --multirun experiment=smoke out=/shared/warm
defaults:
  - submitit_slurm

partition: ???            # your cluster's partition (sinfo -s)
timeout_min: 240          # per job: one (city, planner, seed); a large-city RRT* job is the longest
cpus_per_task: 1          # the planners are single-threaded; run more jobs instead
mem_gb: 16                # a large city is a 100 M-voxel grid, inflated copy and search buffers included
array_parallelism: 64     # jobs of the array running at once
max_num_timeout: 2        # a job killed by the time limit is requeued; its finished runs are skipped
setup:                    # lines of the sbatch script, before the job starts
  - export NUMBA_CACHE_DIR=${oc.env:NUMBA_CACHE_DIR,${hydra.runtime.cwd}/.numba_cache}
  - export PYTHONUNBUFFERED=1
