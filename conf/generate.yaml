# `repro generate`: write a synthetic landmark table + manifest.json to the run directory.
defaults:
  - base_generate
  - hydra: default   # run/sweep directories (conf/hydra/default.yaml)
  - data: synthetic
  - _self_

seed: 0
output:
  table_format: csv.gz

hydra:
  job:
    name: generate
