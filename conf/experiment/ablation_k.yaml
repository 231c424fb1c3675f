# @package _global_
# Ablation: number of mixture components K = 2..8 (paper: K = 4, one per gesture; with
# K > 4 extra components take their majority gesture, with K < 4 some gesture is never
# predicted). 7 values x 5 seeds = 35 jobs.
experiment: ablation_k
hydra:
  sweeper:
    params:
      model.n_components: range(2,9)
      seed: range(5)
