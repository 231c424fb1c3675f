# @package _global_
# Ablation: the per-landmark clip feature (paper: variance). 5 features x 5 seeds = 25 jobs.
experiment: ablation_feature
hydra:
  sweeper:
    params:
      features: variance,std,range,velocity,temporal
      seed: range(5)
