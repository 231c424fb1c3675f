# The local default of `repro run -m`: Hydra's joblib launcher with 2 worker processes (this
# project's reference machine has 2 cores). More workers: hydra.launcher.n_jobs=N. Other
# launchers: hydra/launcher=basic (sequential), submitit_local, submitit_slurm (docs/tracking.md).
defaults:
  - joblib
n_jobs: 2
