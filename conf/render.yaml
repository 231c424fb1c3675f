# `repro render`: synthetic RGB-D clips (colour video + depth archive + sidecar per video) of a
# generated dataset, plus ground_truth.csv.gz and manifest.json (written last). Same data
# options as `repro generate`; video.render.* controls the drawing (conf/video/default.yaml).
defaults:
  - base_render
  - hydra: default   # run/sweep directories (conf/hydra/default.yaml)
  - data: synthetic
  - video: default
  - _self_

hydra:
  job:
    name: render
