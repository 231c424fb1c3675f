# @package _global_
# Ablation: how 21 landmark decisions become one gesture (paper: majority vote, Table II).
# Data, features and the fitted GMM come from the stage cache after the first rule of each
# seed. 2 rules x 5 seeds = 10 jobs.
experiment: ablation_voting
hydra:
  sweeper:
    params:
      voting: majority,sum_log_prob
      seed: range(5)
