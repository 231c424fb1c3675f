# `repro run -m hydra/launcher=slurm`: every job a SLURM job (Hydra's submitit SLURM launcher),
# and a rerun submits only the jobs without results (repro.app.launcher.ResumingSlurmLauncher).
# The settings and their defaults are repro.app.launcher.ResumingSlurmConf's (docs/cluster.md);
# set the cluster's resources on the command line or in a preset (slurm_small, slurm_array), e.g.
#   hydra.launcher.partition=cpu hydra.launcher.timeout_min=30 hydra.launcher.mem_gb=4
defaults:
  - repro_slurm
# A fresh submitit folder per attempt: submitit keys its files by SLURM job id, and job ids
# start again at 1 on a cluster whose controller state was wiped (a rerun into the same sweep
# directory would otherwise read an old job's result).
submitit_folder: ${hydra.sweep.dir}/.submitit/${now:%Y-%m-%d_%H-%M-%S-%f}-${repro_pid:}/%j
