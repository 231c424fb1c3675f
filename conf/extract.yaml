# `repro extract data.path=DIR [video.backend=marker|mediapipe]`: clips -> landmarks.<fmt> +
# manifest.json (metrics: time per frame, hand-found fraction, landmark error vs ground truth).
defaults:
  - base_extract
  - hydra: default   # run/sweep directories (conf/hydra/default.yaml)
  - data: video
  - video: default
  - _self_

hydra:
  job:
    name: extract
