# @package _global_
# Ablation: normalisation of the feature points (paper: z-score with training statistics).
# 4 methods x 5 seeds = 20 jobs.
experiment: ablation_normalisation
hydra:
  sweeper:
    params:
      features.normalise: zscore,none,log_zscore,robust
      seed: range(5)
