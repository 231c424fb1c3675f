# Ablation: 'temporal' per-landmark feature instead of the variance (see src/repro/features.py).
kind: temporal
normalise: zscore
z_reference: camera
min_valid_frames: 2
