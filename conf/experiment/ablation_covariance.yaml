# @package _global_
# Ablation: GMM covariance structure (paper: full). 4 types x 5 seeds = 20 jobs.
#   repro run -m experiment=ablation_covariance
experiment: ablation_covariance
hydra:
  sweeper:
    params:
      model.covariance_type: full,diag,spherical,tied
      seed: range(5)
