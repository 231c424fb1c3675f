# `repro run`: the paper's recognition experiment. Each stage is a config group; pick options
# with `group=option` and change values with `group.key=value`. Schema: src/repro/config.py.
defaults:
  - base_run
  - data: synthetic
  - features: variance
  - model: gmm
  - voting: majority
  - metrics: default
  - baseline: maharani
  - paper: claims
  - video: default
  - robot: default
  - optional experiment: null
  - _self_

seed: 0

hydra:
  job:
    name: run
    chdir: false
  run:
    dir: outputs/run/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
    subdir: ${hydra.job.num}
