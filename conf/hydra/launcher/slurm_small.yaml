# `hydra/launcher=slurm_small`: a small cluster or a group's few nodes, where jobs start soon and
# a sweep should not take every slot: one job per SLURM task, at most 8 tasks at once.
defaults:
  - slurm
timeout_min: 30
cpus_per_task: 1
mem_gb: 2
array_parallelism: 8
jobs_per_task: 1
