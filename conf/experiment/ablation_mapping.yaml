# @package _global_
# Ablation: component -> gesture mapping (interpretation component_mapping). hungarian is the
# one-to-one assignment used by default; majority lets each component take its majority
# gesture. 2 x 5 seeds = 10 jobs.
experiment: ablation_mapping
hydra:
  sweeper:
    params:
      model.mapping: hungarian,majority
      seed: range(5)
