# @package _global_
# The 72-job benchmark sweep: 4 covariance types x 3 features x 6 seeds.
#   repro run -m experiment=ablation_covariance_feature      (benchmarks/sweep_bench.py times it)
experiment: ablation_covariance_feature
hydra:
  sweeper:
    params:
      model.covariance_type: full,diag,spherical,tied
      features: variance,std,range
      seed: range(6)
