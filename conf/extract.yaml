# `repro extract data.path=DIR [video.backend=marker|mediapipe]`: clips -> landmarks.<fmt> +
# manifest.json (metrics: time per frame, hand-found fraction, landmark error vs ground truth).
defaults:
  - base_extract
  - data: video
  - video: default
  - _self_

seed: 0
output:
  table_format: csv.gz

hydra:
  job:
    name: extract
    chdir: false
  run:
    dir: outputs/extract/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  sweep:
    dir: multirun/extract/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
    subdir: ${hydra.job.num}
