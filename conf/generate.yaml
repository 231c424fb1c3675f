# `repro generate`: write a synthetic landmark table + manifest.json to the run directory.
defaults:
  - base_generate
  - data: synthetic
  - _self_

seed: 0
output:
  table_format: csv.gz

hydra:
  job:
    name: generate
    chdir: false
  run:
    dir: outputs/generate/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  sweep:
    dir: multirun/generate/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
    subdir: ${hydra.job.num}
