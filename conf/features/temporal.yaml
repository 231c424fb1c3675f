# Ablation: 'temporal' per-landmark feature instead of the variance (see src/repro/features.py);
# every other feature setting as in the paper's (variance.yaml).
defaults:
  - variance
  - _self_

kind: temporal
