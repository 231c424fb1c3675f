# `hydra/launcher=slurm_array`: a large shared cluster with array and job-count limits, where
# many short tasks cost more in scheduling and start-up than in work: 16 sweep jobs per SLURM
# task (the time limit covers all 16), arrays split at the cluster's MaxArraySize, 64 tasks at once.
defaults:
  - slurm
timeout_min: 120
cpus_per_task: 1
mem_gb: 4
array_parallelism: 64
jobs_per_task: 16
