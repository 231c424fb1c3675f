# @package _global_
# Ablation: EM starts (interpretation em_restarts). n_init=1 is the single run of EM the paper
# describes; n_init=10 keeps the best of ten starts. 2 x 5 seeds = 10 jobs.
experiment: ablation_restarts
hydra:
  sweeper:
    params:
      model.n_init: 1,10
      seed: range(5)
