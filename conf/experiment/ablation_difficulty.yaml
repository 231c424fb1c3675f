# @package _global_
# Ablation: sensor noise / dropout level of the synthetic camera (data.synth.difficulty scales
# every noise level and probability; 0 = perfect sensor, 1 = default). 6 levels x 5 seeds.
experiment: ablation_difficulty
hydra:
  sweeper:
    params:
      data.synth.difficulty: 0,0.5,1,2,4,8
      seed: range(5)
