# @package _global_
# Baselines over seeds: every run computes the paper's GMM, K-means (same K, same vote), the
# Maharani K-means + SVM baseline and a supervised logistic-regression reference on the same
# features; aggregate.csv gives each method's mean and 95 % interval over the seeds. The
# SVM kernel is varied as well. 2 kernels x 8 seeds = 16 jobs.
experiment: ablation_baselines
baseline:
  enabled: true
hydra:
  sweeper:
    params:
      baseline.svm_kernel: rbf,linear
      seed: range(8)
