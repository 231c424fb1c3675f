# Ablation: 'range' per-landmark feature instead of the variance (see src/repro/features.py).
kind: range
normalise: zscore
z_reference: camera
min_valid_frames: 2
