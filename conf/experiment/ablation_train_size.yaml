# @package _global_
# Ablation: training videos per gesture, 4-40 (paper: 20). 4 sizes x 5 seeds = 20 jobs.
experiment: ablation_train_size
hydra:
  sweeper:
    params:
      data.synth.splits.train_videos_per_gesture: 4,10,20,40
      seed: range(5)
