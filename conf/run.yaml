# `repro run`: the paper's recognition experiment. Each stage is a config group; pick options
# with `group=option` and change values with `group.key=value`. Schema: repro.config.RunConfig
# (src/repro/config/commands.py); `repro describe GROUP` lists a group's keys and defaults.
defaults:
  - base_run
  - hydra: default   # run/sweep directories (conf/hydra/default.yaml)
  - data: synthetic
  - features: variance
  - model: gmm
  - voting: majority
  - metrics: default
  - baseline: maharani
  - paper: claims
  - video: default
  - robot: default
  - eval: holdout
  - tracking: mlflow
  - _self_
  # last: an experiment preset overrides this file's values too (seed, cache, sweep)
  - optional experiment: null
  - override hydra/launcher: joblib2   # `-m` runs 2 jobs at a time locally (docs/tracking.md)
  - override hydra/sweeper: compose_once   # checks a sweep's jobs without composing each one

cache:
  dir: ${oc.env:REPRO_CACHE_DIR,${repro_root:}/.cache/repro}

hydra:
  job:
    name: run
  callbacks:
    sweep:
      # Parent MLflow run per multirun, summary.csv / aggregate.csv, failure accounting.
      _target_: repro.app.sweep.SweepCallback
