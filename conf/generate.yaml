# `repro generate`: write a synthetic landmark table + manifest.json to the run directory.
defaults:
  - base_generate
  - hydra: default   # run/sweep directories (conf/hydra/default.yaml)
  - data: synthetic
  - _self_

hydra:
  job:
    name: generate
