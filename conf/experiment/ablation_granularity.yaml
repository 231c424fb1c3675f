# @package _global_
# Ablation: what one GMM point is -- each landmark of each video (paper: 80 x 21 = 1680
# points in 3-D) or each video as one 63-D vector (80 points). 2 x 5 seeds = 10 jobs.
experiment: ablation_granularity
hydra:
  sweeper:
    params:
      model.granularity: points,videos
      seed: range(5)
